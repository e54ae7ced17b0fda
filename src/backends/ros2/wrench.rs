//! Force/torque sensors over ROS 2: `geometry_msgs/WrenchStamped` readings per arm, taken from
//! one writer, judged fresh by arrival, and turned into the base-frame wrench at the arm's tip.

use super::bridge::{SECOND_WRITER, create_subscription};
use super::msg::{Wrench, WrenchStamped};
use crate::diagnostics::Diagnostic;
use nalgebra::{IsometryMatrix3, Vector3};
use ros2_client::{Gid, Node, Subscription};

/// Diagnostic code of a wrench that cannot be used (unknown frame, NaN, undecodable).
pub const BAD_WRENCH: &str = "imp::ros2-bad-wrench";

/// One wrench topic: its reader, the newest reading and when it arrived.
pub struct WrenchIn {
    pub topic: String,
    sub: Subscription<WrenchStamped>,
    latest: Option<WrenchStamped>,
    /// Arrival of the newest reading, ns on the bridge's monotonic clock.
    last_arrival_ns: Option<u64>,
    writer: Option<Gid>,
    num_received: u64,
}

impl WrenchIn {
    pub fn new(node: &mut Node, topic: &str, depth: usize) -> Result<WrenchIn, Diagnostic> {
        Ok(WrenchIn {
            topic: topic.to_string(),
            sub: create_subscription(node, topic, depth)?,
            latest: None,
            last_arrival_ns: None,
            writer: None,
            num_received: 0,
        })
    }

    /// Takes every reading DDS delivered at monotonic `now_ns` / system clock `wall_ns`; keeps
    /// the newest. A reading from a second writer, or with a NaN, is the error (not kept).
    pub fn take(&mut self, now_ns: u64, wall_ns: i64) -> Result<(), Diagnostic> {
        loop {
            let (msg, info) = match self.sub.take() {
                Ok(Some(x)) => x,
                Ok(None) => return Ok(()),
                Err(e) => {
                    return Err(Diagnostic::error(
                        BAD_WRENCH,
                        format!("cannot decode a WrenchStamped on `{}`: {e}", self.topic),
                    )
                    .with_help(
                        "the sensor's message type must be geometry_msgs/msg/WrenchStamped",
                    ));
                }
            };
            self.num_received += 1;
            let gid = info.publisher_gid();
            match self.writer {
                None => self.writer = Some(gid),
                Some(first) if first != gid => {
                    return Err(Diagnostic::error(
                        SECOND_WRITER,
                        format!(
                            "a second writer publishes on `{}`: wrenches come from writer {first:?}, and writer {gid:?} sent one too",
                            self.topic
                        ),
                    )
                    .with_help("only one sensor may publish an arm's wrench topic: stop the other publisher, or use another DDS domain"));
                }
                Some(_) => {}
            }
            let w = &msg.wrench;
            let values = [
                w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
            ];
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(Diagnostic::error(
                    BAD_WRENCH,
                    format!("a wrench on `{}` holds {v}", self.topic),
                )
                .with_help(
                    "the force/torque sensor sent a NaN or infinite reading: check its driver",
                ));
            }
            let received = info.received_timestamp().map_or(wall_ns, |t| t.to_nanos());
            let since = wall_ns.saturating_sub(received).clamp(0, now_ns as i64) as u64;
            self.last_arrival_ns = Some(now_ns - since);
            self.latest = Some(msg);
        }
    }

    pub fn latest(&self) -> Option<&WrenchStamped> {
        self.latest.as_ref()
    }

    /// How long since the newest reading arrived (`None` before the first).
    pub fn silence_ns(&self, now_ns: u64) -> Option<u64> {
        self.last_arrival_ns.map(|t| now_ns.saturating_sub(t))
    }

    pub fn num_received(&self) -> u64 {
        self.num_received
    }
}

/// The wrench `w`, read in a sensor frame placed at `frame_in_base`, as `[force; torque]` in the
/// base frame with the torque about the tip point `tip_in_base`.
pub fn calc_base_wrench(
    w: &Wrench,
    frame_in_base: &IsometryMatrix3<f64>,
    tip_in_base: &Vector3<f64>,
    out: &mut [f64; 6],
) {
    let r = frame_in_base.rotation;
    let f = r * Vector3::new(w.force.x, w.force.y, w.force.z);
    let t_frame = r * Vector3::new(w.torque.x, w.torque.y, w.torque.z);
    // Moved from the sensor's origin to the tip: τ_tip = τ_s + (p_s − p_tip) × f.
    let arm = frame_in_base.translation.vector - tip_in_base;
    let t = t_frame + arm.cross(&f);
    out[..3].copy_from_slice(f.as_slice());
    out[3..].copy_from_slice(t.as_slice());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::ros2::msg::Vector3 as V;
    use nalgebra::{Rotation3, Translation3};

    #[test]
    fn issue_13_wrench_is_rotated_into_the_base_and_moved_to_the_tip() {
        // A sensor frame turned 90° about z, 10 cm beyond the tip along base x.
        let frame = IsometryMatrix3::from_parts(
            Translation3::new(0.6, 0.0, 0.3),
            Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let tip = Vector3::new(0.5, 0.0, 0.3);
        let w = Wrench {
            force: V {
                x: 2.0,
                y: 0.0,
                z: 0.0,
            },
            torque: V {
                x: 0.0,
                y: 0.0,
                z: 0.5,
            },
        };
        let mut out = [0.0; 6];
        calc_base_wrench(&w, &frame, &tip, &mut out);
        // Sensor x is base y: 2 N along base y; at 0.1 m along x that adds 0.2 N·m about z.
        let want = [0.0, 2.0, 0.0, 0.0, 0.0, 0.7];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-12, "{out:?}");
        }
    }
}
