//! Composition by superposition (Eqn 2.3): an immutable controller holding chains, frame slots and elements, and a preallocated `ControlData` per tick; element wrenches are summed per frame, mapped by `Jᵀ`, joint torques summed per chain and scattered into the robot torque vector, then saturated.

pub use super::elements::{ElementKind, ElementParams};
use super::elements::{Layout, Tick, TickInputs, add_jacobian_transpose, bad_index};
use super::error::{ControlError, check_len};
use super::saturation::{Clamp3, RateLimit, TorqueClamp, WrenchLimit};
use nalgebra::{DMatrix, DVector, Isometry3, Vector3, Vector6};

/// A serial chain of the robot: which entries of the robot's torque (and q, q̇) vectors its
/// joints are, in Jacobian-column order.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainSpec {
    pub name: String,
    pub dofs: Vec<usize>,
}

/// A frame on a chain whose pose and Jacobian are supplied each tick (a hand, a tool point).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpec {
    pub name: String,
    pub chain: usize,
    /// Saturation of the summed wrench of all frame-space elements acting at this frame.
    pub limit: Option<WrenchLimit>,
    /// Largest change of the summed force per tick (a force-rate limit times the tick period),
    /// applied after `limit`.
    pub force_step: Option<Clamp3>,
}

/// A named element.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSpec {
    pub name: String,
    pub kind: ElementKind,
}

/// Everything a controller is built from.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ControllerSpec {
    /// Length of the robot torque vector.
    pub num_dof: usize,
    pub chains: Vec<ChainSpec>,
    pub frames: Vec<FrameSpec>,
    pub elements: Vec<ElementSpec>,
    /// Saturation of the composed robot torque vector (norm, or per joint).
    pub torque_limit: Option<TorqueClamp>,
    /// Joint torque limits (per joint, e.g. URDF `effort`), applied after `torque_limit`.
    pub joint_limits: Option<Vec<f64>>,
    /// Torque-rate limit, applied last.
    pub rate_limit: Option<RateLimit>,
}

/// An immutable composition of elements. Build once; run [`Controller::calc_torques`] every tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    spec: ControllerSpec,
    max_chain_dof: usize,
}

/// The pose and Jacobian of a frame slot, filled by the caller (or the model glue) each tick.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameState {
    pub pose: Isometry3<f64>,
    /// 6×n LOCAL_WORLD_ALIGNED Jacobian (rows `[v; ω]`), columns = the chain's DOFs.
    pub jacobian: DMatrix<f64>,
    /// `J̇ q̇` (only inertia shaping reads it).
    pub jdot_qdot: Vector6<f64>,
    /// Measured external wrench at the frame (only inertia shaping reads it).
    pub wrench_ext: Vector6<f64>,
}

/// Per-chain dynamics inputs (only inertia shaping reads them).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainDynamics {
    pub mass_matrix: DMatrix<f64>,
    /// `C q̇ + g`.
    pub bias: DVector<f64>,
}

/// Saturation and fallback events, counted over the life of a `ControlData`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SaturationCounts {
    /// Per element: ticks its own limit clamped.
    pub element: Vec<u64>,
    /// Per element: ticks it fell back after a failed decomposition.
    pub degenerate: Vec<u64>,
    /// Per frame: ticks the summed wrench was clamped.
    pub frame: Vec<u64>,
    /// Per frame: ticks the force-rate limit held the summed force back.
    pub frame_rate: Vec<u64>,
    /// Ticks the robot torque limit clamped.
    pub torque_limit: u64,
    /// Ticks a joint torque limit clamped.
    pub joint_limit: u64,
    /// Ticks the rate limit clamped.
    pub rate_limit: u64,
}

/// What happened in one tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TickReport {
    /// Number of saturations (element, frame-sum and robot-level) that clamped this tick.
    pub num_clamped: u32,
    /// Number of elements that used a fallback this tick.
    pub num_degenerate: u32,
}

/// Per-tick inputs, outputs and the preallocated workspace of one controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlData {
    /// Robot joint positions (length num_dof); set by the caller.
    pub q: DVector<f64>,
    /// Robot joint velocities; set by the caller.
    pub qdot: DVector<f64>,
    /// One per frame slot; set by the caller.
    pub frames: Vec<FrameState>,
    /// One per chain; set by the caller if inertia shaping is used.
    pub dynamics: Vec<ChainDynamics>,
    /// One per element; update in place to change parameters smoothly.
    pub params: Vec<ElementParams>,
    /// One per element: whether it takes part this tick (phases add and remove elements).
    pub active: Vec<bool>,
    /// The composed, saturated robot torque (output).
    pub tau: DVector<f64>,
    /// Last tick's output (for the rate limit).
    pub tau_prev: DVector<f64>,
    /// Per frame slot: the summed wrench of this tick, after its saturation.
    pub frame_wrench: Vec<Vector6<f64>>,
    /// Per frame slot: last tick's summed force (for the force-rate limit). It is kept across
    /// phases, so a limit that comes into force mid-task starts from the force being applied.
    pub frame_force_prev: Vec<Vector3<f64>>,
    /// Per chain: summed chain torques of this tick.
    pub chain_tau: Vec<DVector<f64>>,
    pub counts: SaturationCounts,
    chain_q: Vec<DVector<f64>>,
    chain_qdot: Vec<DVector<f64>>,
    scratch: DVector<f64>,
}

impl ControlData {
    /// Forgets the previous torque (the rate limit then starts from `tau`).
    pub fn reset_rate_limit(&mut self, tau: &[f64]) {
        self.tau_prev.as_mut_slice().copy_from_slice(tau);
    }
}

impl Controller {
    /// Validates the specification: chain DOFs in range and distinct within a chain, element
    /// indices and sizes consistent, limits non-negative.
    pub fn new(spec: ControllerSpec) -> Result<Self, ControlError> {
        let num_dof = spec.num_dof;
        for (ci, ch) in spec.chains.iter().enumerate() {
            for (k, d) in ch.dofs.iter().enumerate() {
                if *d >= num_dof || ch.dofs[..k].contains(d) {
                    return Err(ControlError::BadDof {
                        chain: ci,
                        dof: *d,
                        num_dof,
                    });
                }
            }
        }
        let num_chains = spec.chains.len();
        for f in &spec.frames {
            if f.chain >= num_chains {
                return Err(bad_index("chain", f.chain, num_chains));
            }
            if let Some(l) = &f.limit {
                l.validate()?;
            }
            if let Some(step) = &f.force_step {
                step.validate("force-rate limit")?;
            }
        }
        let layout = Layout {
            chains: &spec.chains,
            frames: &spec.frames,
        };
        for e in &spec.elements {
            e.kind.validate(&layout)?;
        }
        if let Some(l) = &spec.torque_limit {
            l.validate("robot torque limit", num_dof)?;
        }
        if let Some(l) = &spec.joint_limits {
            TorqueClamp::PerAxis(l.clone()).validate("joint torque limits", num_dof)?;
        }
        if let Some(r) = &spec.rate_limit {
            r.validate(num_dof)?;
        }
        let max_chain_dof = spec.chains.iter().map(|c| c.dofs.len()).max().unwrap_or(0);
        Ok(Controller {
            spec,
            max_chain_dof,
        })
    }

    fn layout(&self) -> Layout<'_> {
        Layout {
            chains: &self.spec.chains,
            frames: &self.spec.frames,
        }
    }

    pub fn spec(&self) -> &ControllerSpec {
        &self.spec
    }

    /// The joint count of a chain.
    pub fn chain_num_dof(&self, chain: usize) -> usize {
        self.spec.chains[chain].dofs.len()
    }

    /// Allocates the per-tick data, with the given initial parameters (one per element, kinds
    /// and sizes checked). Frames start at the identity pose with zero Jacobians.
    pub fn make_data(&self, params: Vec<ElementParams>) -> Result<ControlData, ControlError> {
        let s = &self.spec;
        let data = ControlData {
            q: DVector::zeros(s.num_dof),
            qdot: DVector::zeros(s.num_dof),
            frames: s
                .frames
                .iter()
                .map(|f| FrameState {
                    pose: Isometry3::identity(),
                    jacobian: DMatrix::zeros(6, s.chains[f.chain].dofs.len()),
                    jdot_qdot: Vector6::zeros(),
                    wrench_ext: Vector6::zeros(),
                })
                .collect(),
            dynamics: s
                .chains
                .iter()
                .map(|c| ChainDynamics {
                    mass_matrix: DMatrix::identity(c.dofs.len(), c.dofs.len()),
                    bias: DVector::zeros(c.dofs.len()),
                })
                .collect(),
            active: vec![true; params.len()],
            params,
            tau: DVector::zeros(s.num_dof),
            tau_prev: DVector::zeros(s.num_dof),
            frame_wrench: vec![Vector6::zeros(); s.frames.len()],
            frame_force_prev: vec![Vector3::zeros(); s.frames.len()],
            chain_tau: s
                .chains
                .iter()
                .map(|c| DVector::zeros(c.dofs.len()))
                .collect(),
            counts: SaturationCounts {
                element: vec![0; s.elements.len()],
                degenerate: vec![0; s.elements.len()],
                frame: vec![0; s.frames.len()],
                frame_rate: vec![0; s.frames.len()],
                ..Default::default()
            },
            chain_q: s
                .chains
                .iter()
                .map(|c| DVector::zeros(c.dofs.len()))
                .collect(),
            chain_qdot: s
                .chains
                .iter()
                .map(|c| DVector::zeros(c.dofs.len()))
                .collect(),
            scratch: DVector::zeros(self.max_chain_dof),
        };
        self.check_data(&data)?;
        Ok(data)
    }

    /// Checks that `data` fits this controller: sizes of frames, dynamics and every parameter set.
    pub fn check_data(&self, data: &ControlData) -> Result<(), ControlError> {
        let s = &self.spec;
        check_len("q", s.num_dof, data.q.len())?;
        check_len("qdot", s.num_dof, data.qdot.len())?;
        check_len("frame states", s.frames.len(), data.frames.len())?;
        check_len("chain dynamics", s.chains.len(), data.dynamics.len())?;
        check_len("element parameters", s.elements.len(), data.params.len())?;
        for (f, fs) in s.frames.iter().zip(&data.frames) {
            check_len(
                &format!("Jacobian rows of frame `{}`", f.name),
                6,
                fs.jacobian.nrows(),
            )?;
            check_len(
                &format!("Jacobian columns of frame `{}`", f.name),
                s.chains[f.chain].dofs.len(),
                fs.jacobian.ncols(),
            )?;
        }
        for (c, d) in s.chains.iter().zip(&data.dynamics) {
            let n = c.dofs.len();
            check_len("mass matrix rows", n, d.mass_matrix.nrows())?;
            check_len("mass matrix columns", n, d.mass_matrix.ncols())?;
            check_len("bias torques", n, d.bias.len())?;
        }
        for (index, p) in data.params.iter().enumerate() {
            self.check_params(index, p)?;
        }
        Ok(())
    }

    /// Checks one element's parameters: kind, sizes and values.
    pub fn check_params(&self, index: usize, p: &ElementParams) -> Result<(), ControlError> {
        let s = &self.spec;
        let e = s
            .elements
            .get(index)
            .ok_or_else(|| bad_index("element", index, s.elements.len()))?;
        e.kind.check_params(index, &self.layout(), p)
    }

    /// Replaces element `index`'s parameters after checking kind, sizes and values; on error
    /// the old parameters stay.
    pub fn set_params(
        &self,
        data: &mut ControlData,
        index: usize,
        params: ElementParams,
    ) -> Result<(), ControlError> {
        self.check_params(index, &params)?;
        data.params[index] = params;
        Ok(())
    }

    /// The size checks of [`Controller::check_data`], without value checks and allocation-free on success.
    fn check_tick_sizes(&self, data: &ControlData) -> Result<(), ControlError> {
        let s = &self.spec;
        check_len("q", s.num_dof, data.q.len())?;
        check_len("qdot", s.num_dof, data.qdot.len())?;
        check_len("tau", s.num_dof, data.tau.len())?;
        check_len("previous tau", s.num_dof, data.tau_prev.len())?;
        check_len("frame states", s.frames.len(), data.frames.len())?;
        check_len("frame wrenches", s.frames.len(), data.frame_wrench.len())?;
        check_len("frame forces", s.frames.len(), data.frame_force_prev.len())?;
        check_len("chain dynamics", s.chains.len(), data.dynamics.len())?;
        check_len("element parameters", s.elements.len(), data.params.len())?;
        for (f, fs) in s.frames.iter().zip(&data.frames) {
            let n = s.chains[f.chain].dofs.len();
            check_len("Jacobian rows", 6, fs.jacobian.nrows())?;
            check_len("Jacobian columns", n, fs.jacobian.ncols())?;
        }
        for (c, d) in s.chains.iter().zip(&data.dynamics) {
            let n = c.dofs.len();
            check_len("mass matrix rows", n, d.mass_matrix.nrows())?;
            check_len("mass matrix columns", n, d.mass_matrix.ncols())?;
            check_len("bias torques", n, d.bias.len())?;
        }
        let layout = self.layout();
        for (index, (e, p)) in s.elements.iter().zip(&data.params).enumerate() {
            e.kind.check_sizes(index, &layout, p)?;
        }
        Ok(())
    }

    /// One control tick: reads `data.q`, `data.qdot`, `data.frames`, `data.dynamics` and
    /// `data.params`, writes `data.tau`. Allocates nothing. Sizes and kinds are checked first
    /// (cheaply, so a parameter set replaced by hand cannot cause a panic); values are checked
    /// by [`Controller::set_params`] and [`Controller::check_data`].
    pub fn calc_torques(&self, data: &mut ControlData) -> Result<TickReport, ControlError> {
        self.check_tick_sizes(data)?;
        let s = &self.spec;
        let mut report = TickReport::default();
        let ControlData {
            q,
            qdot,
            frames,
            dynamics,
            params,
            active,
            tau,
            tau_prev,
            frame_wrench,
            frame_force_prev,
            chain_tau,
            counts,
            chain_q,
            chain_qdot,
            scratch,
        } = data;

        // 1. Gather chain states and clear accumulators.
        for (ci, ch) in s.chains.iter().enumerate() {
            for (k, d) in ch.dofs.iter().enumerate() {
                chain_q[ci][k] = q[*d];
                chain_qdot[ci][k] = qdot[*d];
            }
            chain_tau[ci].fill(0.0);
        }
        frame_wrench.iter_mut().for_each(|w| *w = Vector6::zeros());

        // 2. Each active element adds its wrench to a frame sum or its torques to a chain.
        let mut tick = Tick {
            input: TickInputs {
                layout: self.layout(),
                frames,
                dynamics,
                chain_q,
                chain_qdot,
            },
            frame_wrench,
            chain_tau,
            scratch,
        };
        for (index, (e, p)) in s.elements.iter().zip(params.iter()).enumerate() {
            if !active.get(index).copied().unwrap_or(true) {
                continue;
            }
            let outcome = e.kind.apply(index, p, &mut tick)?;
            if outcome.clamped {
                counts.element[index] += 1;
                report.num_clamped += 1;
            }
            if outcome.degenerate {
                counts.degenerate[index] += 1;
                report.num_degenerate += 1;
            }
        }

        // 3. Saturate each frame's sum, then Jᵀ w into the frame's chain.
        for (fi, f) in s.frames.iter().enumerate() {
            let w = &mut frame_wrench[fi];
            if let Some(l) = &f.limit
                && l.apply(w)
            {
                counts.frame[fi] += 1;
                report.num_clamped += 1;
            }
            let mut force = w.fixed_rows::<3>(0).into_owned();
            if let Some(step) = &f.force_step
                && step.apply_step(&mut force, &frame_force_prev[fi])
            {
                w.fixed_rows_mut::<3>(0).copy_from(&force);
                counts.frame_rate[fi] += 1;
                report.num_clamped += 1;
            }
            frame_force_prev[fi] = force;
            add_jacobian_transpose(
                &frames[fi].jacobian.fixed_rows::<6>(0),
                w,
                chain_tau[f.chain].as_mut_slice(),
            );
        }

        // 4. Scatter into the robot vector (chains may share joints: contributions add).
        tau.fill(0.0);
        for (ci, ch) in s.chains.iter().enumerate() {
            for (k, d) in ch.dofs.iter().enumerate() {
                tau[*d] += chain_tau[ci][k];
            }
        }

        // 5. A NaN or infinite state or parameter must never reach the robot.
        if !tau.iter().all(|t| t.is_finite()) {
            let bad = tau
                .iter()
                .copied()
                .find(|t| !t.is_finite())
                .unwrap_or(f64::NAN);
            tau.fill(0.0);
            return Err(ControlError::BadValue {
                what: "composed torque (a state, pose or parameter is not finite); output zeroed"
                    .into(),
                value: bad,
            });
        }

        // 6. Robot-level saturation.
        self.saturate_robot(tau, tau_prev, counts, &mut report);
        Ok(report)
    }

    /// The robot torque limit, then the joint torque limits, then the rate limit; remembers the
    /// result for the next tick's rate limit.
    fn saturate_robot(
        &self,
        tau: &mut DVector<f64>,
        tau_prev: &mut DVector<f64>,
        counts: &mut SaturationCounts,
        report: &mut TickReport,
    ) {
        let s = &self.spec;
        if let Some(l) = &s.torque_limit
            && l.apply(tau.as_mut_slice())
        {
            counts.torque_limit += 1;
            report.num_clamped += 1;
        }
        if let Some(l) = &s.joint_limits
            && super::saturation::clamp_per_axis(tau.as_mut_slice(), l)
        {
            counts.joint_limit += 1;
            report.num_clamped += 1;
        }
        if let Some(r) = &s.rate_limit
            && r.apply(tau.as_mut_slice(), tau_prev.as_slice())
        {
            counts.rate_limit += 1;
            report.num_clamped += 1;
        }
        tau_prev.copy_from(tau);
    }
}
