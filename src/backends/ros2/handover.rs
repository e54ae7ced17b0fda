//! The hand-over to the robot's own hold at the end of the final stop: ros2_control's
//! `/controller_manager/switch_controller` service (`controller_manager_msgs/srv/SwitchController`)
//! activates the hold controller the bridge block names (`hold_controller`) and deactivates the
//! effort controllers imp commanded, once the arm was damped to rest.

use super::bridge::{Bridge, bridge_qos};
use super::config::CommandMapping;
use crate::diagnostics::Diagnostic;
use ros2_client::dds::{Client, ServiceMapping};
use ros2_client::{Message, Name, RmwRequestId, ServiceTypeName};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Diagnostic code of a hand-over that cannot be set up or did not happen.
pub const HOLD_SWITCH: &str = "imp::ros2-hold-switch";
/// The controller manager's switch service.
pub const SWITCH_SERVICE: &str = "/controller_manager/switch_controller";
/// How long the final stop waits for the controller manager's answer by default.
pub const DEFAULT_SWITCH_TIMEOUT: Duration = Duration::from_millis(500);
/// `SwitchController.srv`'s `STRICT`: the switch fails if anything goes wrong.
pub const STRICT: i32 = 2;

/// `builtin_interfaces/msg/Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RosDuration {
    pub sec: i32,
    pub nanosec: u32,
}

impl RosDuration {
    pub fn from_duration(d: Duration) -> RosDuration {
        RosDuration {
            sec: d.as_secs().min(i32::MAX as u64) as i32,
            nanosec: d.subsec_nanos(),
        }
    }
}

/// The request of `controller_manager_msgs/srv/SwitchController`, field by field as in
/// ros2_control's `controller_manager_msgs/srv/SwitchController.srv` (Jazzy and later).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SwitchRequest {
    pub activate_controllers: Vec<String>,
    pub deactivate_controllers: Vec<String>,
    pub strictness: i32,
    pub activate_asap: bool,
    pub timeout: RosDuration,
}

impl Message for SwitchRequest {}

/// The response: `bool ok` (newer controller managers add `string message` after it, which
/// is not read).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SwitchResponse {
    pub ok: bool,
}

impl Message for SwitchResponse {}

/// How the switch went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchOutcome {
    /// The controller manager answered `ok` after this long.
    Switched(Duration),
    /// It answered `ok: false` after this long.
    Refused(Duration),
    /// No answer within the timeout.
    Unanswered(Duration),
    /// The request could not be published.
    NotSent,
}

impl SwitchOutcome {
    pub fn is_switched(&self) -> bool {
        matches!(self, SwitchOutcome::Switched(_))
    }
}

/// The controller a forward command controller's topic belongs to: `/NAME/commands` (its
/// `~/commands` subscription) is controller `NAME`.
pub fn controller_of_topic(topic: &str) -> Option<&str> {
    let rest = topic.strip_suffix("/commands")?;
    let name = rest.rsplit('/').next()?;
    (!name.is_empty()).then_some(name)
}

/// The controllers to deactivate for `commands`: each effort topic's controller.
pub fn effort_controllers(commands: &CommandMapping) -> Result<Vec<String>, Diagnostic> {
    let CommandMapping::Effort { controllers } = commands else {
        return Err(Diagnostic::error(
            HOLD_SWITCH,
            "`hold_controller` needs ros2_control's controller manager, which a Baxter (`commands baxter`) does not have",
        )
        .with_help("drop `hold_controller`: Baxter leaves torque mode after its joint command timeout (docs/robots.md)"));
    };
    let mut out: Vec<String> = Vec::new();
    for c in controllers {
        let Some(name) = controller_of_topic(&c.topic) else {
            return Err(Diagnostic::error(
                HOLD_SWITCH,
                format!(
                    "cannot tell which controller reads effort topic `{}`, to deactivate it for `hold_controller`",
                    c.topic
                ),
            )
            .with_help("a forward effort controller NAME reads `/NAME/commands`: give the effort topic in that form"));
        };
        if !out.iter().any(|o| o == name) {
            out.push(name.to_string());
        }
    }
    Ok(out)
}

/// The service mapping of the robot's ROS 2 middleware: Cyclone DDS's unless
/// `RMW_IMPLEMENTATION` names Fast DDS or Connext (the enhanced RPC-over-DDS mapping).
pub fn service_mapping(rmw: Option<&str>) -> ServiceMapping {
    match rmw {
        Some(r) if r.contains("fastrtps") || r.contains("connext") => ServiceMapping::Enhanced,
        _ => ServiceMapping::Cyclone,
    }
}

/// The client of the switch service, made when the backend binds.
pub struct Handover {
    controller: String,
    deactivate: Vec<String>,
    timeout: Duration,
    client: Client<SwitchRequest, SwitchResponse>,
}

impl Handover {
    /// The client on `bridge`'s node, once a controller manager serves the switch (waits up
    /// to `wait` for DDS discovery to find its request reader).
    pub fn connect(
        bridge: &mut Bridge,
        controller: &str,
        timeout: Duration,
        wait: Duration,
    ) -> Result<Handover, Diagnostic> {
        let deactivate = effort_controllers(&bridge.config().commands)?;
        let qos = bridge_qos(10);
        let name = Name::parse(SWITCH_SERVICE)
            .map_err(|e| Diagnostic::error(HOLD_SWITCH, format!("bad service name: {e:?}")))?;
        let rmw = std::env::var("RMW_IMPLEMENTATION").ok();
        let client = bridge
            .node_mut()
            .create_client::<SwitchRequest, SwitchResponse>(
                service_mapping(rmw.as_deref()),
                &name,
                &ServiceTypeName::new("controller_manager_msgs", "SwitchController"),
                qos.clone(),
                qos,
            )
            .map_err(|e| {
                Diagnostic::error(
                    HOLD_SWITCH,
                    format!("cannot create the client of `{SWITCH_SERVICE}`: {e:?}"),
                )
            })?;
        let deadline = Instant::now() + wait;
        let request_topic = "rq/controller_manager/switch_controllerRequest";
        while bridge.discovered_readers(request_topic) == 0 {
            if Instant::now() >= deadline {
                return Err(Diagnostic::error(
                    HOLD_SWITCH,
                    format!(
                        "`hold_controller \"{controller}\"` was asked for, but no controller manager serves `{SWITCH_SERVICE}` (none found within {:.1} s); no torque was sent",
                        wait.as_secs_f64()
                    ),
                )
                .with_help("start ros2_control's controller_manager on the same DDS domain (with the hold controller loaded and configured), or drop `hold_controller`"));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(Handover {
            controller: controller.to_string(),
            deactivate,
            timeout,
            client,
        })
    }

    /// The hold controller's name.
    pub fn controller(&self) -> &str {
        &self.controller
    }

    /// The request: activate the hold controller, deactivate the effort controllers, strictly.
    pub fn request(&self) -> SwitchRequest {
        SwitchRequest {
            activate_controllers: vec![self.controller.clone()],
            deactivate_controllers: self.deactivate.clone(),
            strictness: STRICT,
            activate_asap: true,
            timeout: RosDuration::from_duration(self.timeout),
        }
    }

    /// Sends the switch and waits up to the timeout for its answer, calling `meanwhile` (one
    /// period of damping) until it comes.
    pub fn switch(&self, mut meanwhile: impl FnMut()) -> SwitchOutcome {
        let start = Instant::now();
        let Ok(id) = self.client.send_request(self.request()) else {
            return SwitchOutcome::NotSent;
        };
        loop {
            if let Some(ok) = self.answer(id) {
                return match ok {
                    true => SwitchOutcome::Switched(start.elapsed()),
                    false => SwitchOutcome::Refused(start.elapsed()),
                };
            }
            if start.elapsed() >= self.timeout {
                return SwitchOutcome::Unanswered(start.elapsed());
            }
            meanwhile();
        }
    }

    /// The answer to request `id`, if it came (answers to other requests are skipped).
    fn answer(&self, id: RmwRequestId) -> Option<bool> {
        loop {
            match self.client.receive_response() {
                Ok(Some((rid, r))) if rid == id => return Some(r.ok),
                Ok(Some(_)) => continue,
                Ok(None) | Err(_) => return None,
            }
        }
    }

    /// The final stop's words for a switch that happened.
    pub fn describe_switched(&self, o: &SwitchOutcome) -> String {
        let ms = match o {
            SwitchOutcome::Switched(d) => d.as_secs_f64() * 1e3,
            _ => 0.0,
        };
        format!(
            "switched to the robot's hold controller `{}` (deactivated {}; the controller manager answered in {ms:.0} ms)",
            self.controller,
            self.deactivate.join(", ")
        )
    }

    /// The final stop's words for a switch that did not happen.
    pub fn describe_failed(&self, o: &SwitchOutcome) -> String {
        let ms = |d: &Duration| d.as_secs_f64() * 1e3;
        match o {
            SwitchOutcome::Refused(d) => format!(
                "the controller manager refused the switch to `{}` (answered in {:.0} ms)",
                self.controller,
                ms(d)
            ),
            SwitchOutcome::Unanswered(_) => format!(
                "the controller manager did not answer the switch to `{}` within {:.0} ms",
                self.controller,
                ms(&self.timeout)
            ),
            SwitchOutcome::NotSent => format!(
                "the switch to `{}` could not be sent to the controller manager",
                self.controller
            ),
            SwitchOutcome::Switched(_) => self.describe_switched(o),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::ros2::config::EffortController;

    #[test]
    fn each_effort_topic_names_its_controller() {
        assert_eq!(
            controller_of_topic("/effort_controller/commands"),
            Some("effort_controller")
        );
        assert_eq!(controller_of_topic("/left/arm/commands"), Some("arm"));
        assert_eq!(controller_of_topic("/commands"), None);
        assert_eq!(controller_of_topic("/effort_controller/cmd"), None);
        let ctl = |t: &str| EffortController {
            topic: t.into(),
            joint_order: vec![],
        };
        let two = CommandMapping::Effort {
            controllers: vec![ctl("/l/commands"), ctl("/r/commands"), ctl("/r/commands")],
        };
        assert_eq!(effort_controllers(&two).expect("names"), ["l", "r"]);
        let bad = CommandMapping::Effort {
            controllers: vec![ctl("/torques")],
        };
        let d = effort_controllers(&bad).expect_err("no controller name");
        assert_eq!(d.code, HOLD_SWITCH);
        assert!(d.message.contains("`/torques`"));
        let baxter = CommandMapping::baxter(vec![("left".into(), vec![])]);
        assert!(effort_controllers(&baxter).is_err());
    }

    #[test]
    fn the_mapping_follows_the_rmw() {
        assert_eq!(service_mapping(None), ServiceMapping::Cyclone);
        assert_eq!(
            service_mapping(Some("rmw_cyclonedds_cpp")),
            ServiceMapping::Cyclone
        );
        assert_eq!(
            service_mapping(Some("rmw_fastrtps_cpp")),
            ServiceMapping::Enhanced
        );
    }

    #[test]
    fn durations_split_into_seconds_and_nanoseconds() {
        let d = RosDuration::from_duration(Duration::from_millis(1500));
        assert_eq!((d.sec, d.nanosec), (1, 500_000_000));
    }
}
