//! Force tracking at tick time: each active force element steps its offset against its arm's
//! sensed tip force, and the offsets are added to the references they drive; on `remove`, the
//! offset an element built stays in the reference.

use super::ScheduleData;
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use nalgebra::{Translation3, Vector3};

impl Schedule {
    /// Steps every active force element against the sensed tip wrenches (`[force; torque]` per
    /// arm, base frame) and adds what they built to the references they drive. Call after
    /// [`Schedule::calc_references`] has written this tick's references. Allocates nothing.
    pub(super) fn calc_force_tracking(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        wrenches: &[[f64; 6]],
    ) {
        let dt = self.dt();
        for track in sd.poses.iter_mut().flatten() {
            track.force_offset = Vector3::zeros();
        }
        for f in 0..self.elements.len() {
            if !sd.active[f] {
                continue;
            }
            let arm = self.elements[f].arm;
            let Some(ft) = cdata.params[f].force_tracking_mut() else {
                continue;
            };
            let sensed = arm
                .and_then(|a| wrenches.get(a))
                .map_or(Vector3::repeat(f64::NAN), |w| {
                    Vector3::new(w[0], w[1], w[2])
                });
            let offset = ft.step(&sensed, dt);
            let (e, d) = (ft.element, ft.direction);
            if let Some(Some(track)) = sd.poses.get_mut(e) {
                track.force_offset += d * offset;
            }
        }
        for (e, track) in sd.poses.iter().enumerate() {
            if let Some(track) = track
                && track.force_offset != Vector3::zeros()
                && let Some(c) = cdata.params[e].pose_impedance_mut()
            {
                c.reference
                    .append_translation_mut(&Translation3::from(track.force_offset));
            }
        }
    }

    /// Resets force element `f`'s offset when it is switched on.
    pub(super) fn start_force(&self, cdata: &mut ControlData, f: usize) {
        if let Some(ft) = cdata.params[f].force_tracking_mut() {
            ft.offset = 0.0;
        }
    }

    /// Switches force element `f` off: the offset it built stays in the reference it drove,
    /// whose later moves start from there.
    pub(super) fn release_force(&self, sd: &mut ScheduleData, cdata: &mut ControlData, f: usize) {
        let Some(ft) = cdata.params[f].force_tracking_mut() else {
            return;
        };
        let o = ft.direction * ft.offset;
        ft.offset = 0.0;
        if let Some(Some(track)) = sd.poses.get_mut(ft.element) {
            track.segment.from_position += o;
            track.segment.to_position += o;
            for (p, _) in track.waypoints.iter_mut() {
                *p += o;
            }
            track.state.position += o;
            track.force_offset -= o;
        }
    }
}
