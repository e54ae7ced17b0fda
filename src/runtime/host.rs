//! The host-fed backend of an embedded controller: the host sets the joint state and the tip wrenches before each tick and reads the torques after it, in its own joint order, bound to the model's by name.

use super::backend::{Backend, BackendFault, calc_wrench_probes};
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::runtime::sequencer::Event;

/// A backend whose robot is the host's loop: nothing is read or written but these buffers.
pub struct HostBackend {
    /// The host's joint names, in the host's order.
    names: Vec<String>,
    /// The model degree of freedom of each host joint, set by `bind`.
    to_model: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    /// `[force; torque]` per arm, base frame, the world's wrench on the tip.
    wrenches: Vec<[f64; 6]>,
    /// Whether the last tick passed wrenches. True until the first tick: a host is taken to
    /// pass them with every tick, so a script with a force element may start; a tick without
    /// them then stops it safely.
    has_wrench: bool,
    t: f64,
}

/// A host's joint binding that does not fit the script's model.
pub const BAD_HOST_JOINTS: &str = "imp::host-joints";
/// A scheduled event (grip, push, release) that a host-fed backend cannot carry out.
pub const HOST_EVENT: &str = "imp::host-event";

impl HostBackend {
    /// A backend for a host whose q, q̇ and τ vectors follow `names`.
    pub fn new(names: Vec<String>) -> Self {
        HostBackend {
            names,
            to_model: Vec::new(),
            q: Vec::new(),
            qd: Vec::new(),
            tau: Vec::new(),
            wrenches: Vec::new(),
            has_wrench: true,
            t: 0.0,
        }
    }

    /// The number of joints the host passes.
    pub fn num_joints(&self) -> usize {
        self.names.len()
    }

    /// The number of arms whose tip wrench the host may pass.
    pub fn num_arms(&self) -> usize {
        self.wrenches.len()
    }

    /// Sets the state of the next tick: time `t`, and `q`, `qd` in the host's order (as long as
    /// the host's joint list). Joints of the model the host does not pass keep their start.
    /// Allocates nothing.
    pub fn set_state(&mut self, t: f64, q: &[f64], qd: &[f64]) {
        self.t = t;
        for ((&m, &qi), &qdi) in self.to_model.iter().zip(q).zip(qd) {
            self.q[m] = qi;
            self.qd[m] = qdi;
        }
    }

    /// Sets the tip wrenches of the next tick, `6 × num_arms` values, or none (no sensor).
    pub fn set_wrenches(&mut self, wrenches: Option<&[f64]>) {
        self.has_wrench = wrenches.is_some();
        if let Some(w) = wrenches {
            for (out, w) in self.wrenches.iter_mut().zip(w.chunks_exact(6)) {
                out.copy_from_slice(w);
            }
        }
    }

    /// The last tick's torques in the host's order (`out` as long as the host's joint list).
    pub fn torques(&self, out: &mut [f64]) {
        for (o, &m) in out.iter_mut().zip(&self.to_model) {
            *o = self.tau[m];
        }
    }

    /// Writes zero torques (the task is over, or the tick was refused).
    pub fn zero_torques(&mut self) {
        self.tau.fill(0.0);
    }
}

impl Backend for HostBackend {
    fn name(&self) -> &'static str {
        "host"
    }

    /// Maps the host's joints onto the model's: every name must be a model joint, once, and
    /// every joint of the script's arms must be among them.
    fn bind(&mut self, joints: &[String], schedule: &Schedule) -> Result<(), Diagnostic> {
        let bad = |msg: String| {
            Diagnostic::error(BAD_HOST_JOINTS, msg)
                .with_help(format!("the model's joints are: {}", joints.join(", ")))
        };
        let mut to_model = Vec::with_capacity(self.names.len());
        for (i, name) in self.names.iter().enumerate() {
            let Some(m) = joints.iter().position(|j| j == name) else {
                return Err(bad(format!(
                    "the host's joint `{name}` is not a joint of the script's robot"
                )));
            };
            if self.names[..i].contains(name) {
                return Err(bad(format!("the host passes joint `{name}` twice")));
            }
            to_model.push(m);
        }
        for arm in &schedule.arms {
            if let Some(&d) = arm.chain.dofs().iter().find(|d| !to_model.contains(d)) {
                return Err(bad(format!(
                    "arm `{}` drives joint `{}`, which the host does not pass",
                    arm.name, joints[d]
                )));
            }
        }
        let n = joints.len();
        self.to_model = to_model;
        self.q = schedule
            .robot
            .start_q
            .clone()
            .unwrap_or_else(|| vec![0.0; n]);
        self.q.resize(n, 0.0);
        self.qd = vec![0.0; n];
        self.tau = vec![0.0; n];
        self.wrenches = vec![[0.0; 6]; schedule.arms.len()];
        Ok(())
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn read_state(&mut self, q: &mut [f64], qd: &mut [f64]) -> Result<(), BackendFault> {
        q.copy_from_slice(&self.q);
        qd.copy_from_slice(&self.qd);
        Ok(())
    }

    fn calc_probes(&mut self, schedule: &Schedule, out: &mut [f64]) {
        calc_wrench_probes(schedule, out, |arm, w| self.read_tip_wrench(arm, w));
    }

    fn read_tip_wrench(&mut self, arm: usize, out: &mut [f64; 6]) -> Result<bool, BackendFault> {
        match self.wrenches.get(arm) {
            Some(w) if self.has_wrench => {
                *out = *w;
                Ok(true)
            }
            _ => {
                out.fill(0.0);
                Ok(false)
            }
        }
    }

    fn apply(&mut self, _schedule: &Schedule, event: &Event) -> Result<(), BackendFault> {
        let what = match event {
            Event::Grip { .. } => "a grip",
            Event::Push { .. } => "a push",
            Event::Release { .. } => "a release",
            _ => "a scene event",
        };
        Err(BackendFault::new(
            HOST_EVENT,
            format!("an embedded controller cannot carry out {what}: the host owns the robot"),
        ))
    }

    fn write_torques(&mut self, tau: &[f64]) -> Result<(), BackendFault> {
        self.tau.copy_from_slice(tau);
        Ok(())
    }

    fn advance(&mut self) -> Result<(), BackendFault> {
        Ok(())
    }
}
