//! Composition by superposition (Eqn 2.3): an immutable controller holding chains, frame slots and elements, and a preallocated `ControlData` per tick; element wrenches are summed per frame, mapped by `Jᵀ`, joint torques summed per chain and scattered into the robot torque vector, then saturated.

use super::elements::{
    CartesianParams, CartesianSpringDamper, ElementOutcome, FieldParams, InertiaInputs,
    InertiaShaping, InertiaShapingParams, JointParams, JointSpringDamper, TwoFrameParams,
    TwoFrameSpring, UnilateralField, add_jacobian_transpose, calc_twist,
};
use super::error::{ControlError, check_len};
use super::nullspace::{ImpedanceNullspace, ImpedanceNullspaceParams, NullspaceProjection};
use super::saturation::{RateLimit, TorqueClamp, WrenchLimit};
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
}

/// One element and where it acts.
#[allow(clippy::large_enum_variant)] // stored once per element; boxing would only add indirection
#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    Cartesian {
        frame: usize,
        element: CartesianSpringDamper,
    },
    Joint {
        chain: usize,
        element: JointSpringDamper,
    },
    TwoFrame {
        frame_a: usize,
        frame_b: usize,
        element: TwoFrameSpring,
    },
    Field {
        frame: usize,
        element: UnilateralField,
    },
    NullspaceProjection {
        frame: usize,
        element: NullspaceProjection,
    },
    ImpedanceNullspace {
        frame: usize,
        element: ImpedanceNullspace,
    },
    InertiaShaping {
        frame: usize,
        element: InertiaShaping,
    },
}

impl ElementKind {
    /// The kind's name, as used in error messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            ElementKind::Cartesian { .. } => "cartesian",
            ElementKind::Joint { .. } => "joint",
            ElementKind::TwoFrame { .. } => "two-frame",
            ElementKind::Field { .. } => "field",
            ElementKind::NullspaceProjection { .. } => "nullspace-projection",
            ElementKind::ImpedanceNullspace { .. } => "impedance-nullspace",
            ElementKind::InertiaShaping { .. } => "inertia-shaping",
        }
    }
}

/// A named element.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSpec {
    pub name: String,
    pub kind: ElementKind,
}

/// Per-tick parameters, one per element, of the matching kind.
#[allow(clippy::large_enum_variant)] // kept inline so a tick reads them without pointer chasing
#[derive(Clone, Debug, PartialEq)]
pub enum ElementParams {
    Cartesian(CartesianParams),
    Joint(JointParams),
    TwoFrame(TwoFrameParams),
    Field(FieldParams),
    /// The joint impedance that is projected.
    NullspaceProjection(JointParams),
    ImpedanceNullspace(ImpedanceNullspaceParams),
    InertiaShaping(InertiaShapingParams),
}

impl ElementParams {
    pub fn kind_name(&self) -> &'static str {
        match self {
            ElementParams::Cartesian(_) => "cartesian",
            ElementParams::Joint(_) => "joint",
            ElementParams::TwoFrame(_) => "two-frame",
            ElementParams::Field(_) => "field",
            ElementParams::NullspaceProjection(_) => "nullspace-projection",
            ElementParams::ImpedanceNullspace(_) => "impedance-nullspace",
            ElementParams::InertiaShaping(_) => "inertia-shaping",
        }
    }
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

fn bad_index(what: &str, index: usize, count: usize) -> ControlError {
    ControlError::BadIndex {
        what: what.to_string(),
        index,
        count,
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
        let num_frames = spec.frames.len();
        for f in &spec.frames {
            if f.chain >= num_chains {
                return Err(bad_index("chain", f.chain, num_chains));
            }
            if let Some(l) = &f.limit {
                l.validate()?;
            }
        }
        let frame_chain_dofs = |f: usize| -> Result<usize, ControlError> {
            if f >= num_frames {
                return Err(bad_index("frame", f, num_frames));
            }
            Ok(spec.chains[spec.frames[f].chain].dofs.len())
        };
        for e in &spec.elements {
            match &e.kind {
                ElementKind::Cartesian { frame, element } => {
                    frame_chain_dofs(*frame)?;
                    if let Some(l) = &element.limit {
                        l.validate()?;
                    }
                }
                ElementKind::Joint { chain, element } => {
                    let ch = spec
                        .chains
                        .get(*chain)
                        .ok_or(bad_index("chain", *chain, num_chains))?;
                    if let Some(l) = &element.limit {
                        l.validate("joint element torque limit", ch.dofs.len())?;
                    }
                }
                ElementKind::TwoFrame {
                    frame_a,
                    frame_b,
                    element,
                } => {
                    frame_chain_dofs(*frame_a)?;
                    frame_chain_dofs(*frame_b)?;
                    if let Some(l) = &element.limit {
                        l.validate("two-frame force limit")?;
                    }
                }
                ElementKind::Field { frame, element } => {
                    frame_chain_dofs(*frame)?;
                    if let Some(l) = &element.limit {
                        l.validate("field force limit")?;
                    }
                }
                ElementKind::NullspaceProjection { frame, element } => {
                    check_len(
                        "nullspace projection joints",
                        frame_chain_dofs(*frame)?,
                        element.num_dof(),
                    )?;
                }
                ElementKind::ImpedanceNullspace { frame, element } => {
                    check_len(
                        "impedance nullspace joints",
                        frame_chain_dofs(*frame)?,
                        element.num_dof(),
                    )?;
                }
                ElementKind::InertiaShaping { frame, element } => {
                    element.validate(frame_chain_dofs(*frame)?)?;
                }
            }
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
            chain_tau: s
                .chains
                .iter()
                .map(|c| DVector::zeros(c.dofs.len()))
                .collect(),
            counts: SaturationCounts {
                element: vec![0; s.elements.len()],
                degenerate: vec![0; s.elements.len()],
                frame: vec![0; s.frames.len()],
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
        let wrong = || ControlError::WrongParams {
            index,
            expected: e.kind.kind_name(),
            got: p.kind_name(),
        };
        match (&e.kind, p) {
            (ElementKind::Cartesian { .. }, ElementParams::Cartesian(p)) => p.validate(),
            (ElementKind::Joint { chain, .. }, ElementParams::Joint(p)) => {
                p.validate(s.chains[*chain].dofs.len())
            }
            (ElementKind::TwoFrame { .. }, ElementParams::TwoFrame(p)) => p.validate(),
            (ElementKind::Field { .. }, ElementParams::Field(p)) => p.validate(),
            (
                ElementKind::NullspaceProjection { element, .. },
                ElementParams::NullspaceProjection(p),
            ) => p.validate(element.num_dof()),
            (
                ElementKind::ImpedanceNullspace { element, .. },
                ElementParams::ImpedanceNullspace(p),
            ) => element.validate_params(p),
            (ElementKind::InertiaShaping { .. }, ElementParams::InertiaShaping(p)) => {
                p.impedance.validate()
            }
            _ => Err(wrong()),
        }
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
        let joint = |p: &JointParams, n: usize| -> Result<(), ControlError> {
            check_len("joint stiffness rows", n, p.stiffness.nrows())?;
            check_len("joint stiffness columns", n, p.stiffness.ncols())?;
            check_len("joint damping rows", n, p.damping.nrows())?;
            check_len("joint damping columns", n, p.damping.ncols())?;
            check_len("joint reference", n, p.reference.len())?;
            check_len("joint reference velocity", n, p.reference_velocity.len())
        };
        for (index, (e, p)) in s.elements.iter().zip(&data.params).enumerate() {
            match (&e.kind, p) {
                (ElementKind::Joint { chain, .. }, ElementParams::Joint(p)) => {
                    joint(p, s.chains[*chain].dofs.len())?
                }
                (
                    ElementKind::NullspaceProjection { element, .. },
                    ElementParams::NullspaceProjection(p),
                ) => joint(p, element.num_dof())?,
                (
                    ElementKind::ImpedanceNullspace { element, .. },
                    ElementParams::ImpedanceNullspace(p),
                ) => check_len("nullspace reference", element.num_dof(), p.reference.len())?,
                (ElementKind::Cartesian { .. }, ElementParams::Cartesian(_))
                | (ElementKind::TwoFrame { .. }, ElementParams::TwoFrame(_))
                | (ElementKind::Field { .. }, ElementParams::Field(_))
                | (ElementKind::InertiaShaping { .. }, ElementParams::InertiaShaping(_)) => {}
                _ => {
                    return Err(ControlError::WrongParams {
                        index,
                        expected: e.kind.kind_name(),
                        got: p.kind_name(),
                    });
                }
            }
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
            chain_tau,
            counts,
            chain_q,
            chain_qdot,
            scratch,
        } = data;

        // Gather chain states and clear accumulators.
        for (ci, ch) in s.chains.iter().enumerate() {
            for (k, d) in ch.dofs.iter().enumerate() {
                chain_q[ci][k] = q[*d];
                chain_qdot[ci][k] = qdot[*d];
            }
            chain_tau[ci].fill(0.0);
        }
        frame_wrench.iter_mut().for_each(|w| *w = Vector6::zeros());

        let frame_twist = |f: usize| -> Vector6<f64> {
            calc_twist(
                &frames[f].jacobian.fixed_rows::<6>(0),
                chain_qdot[s.frames[f].chain].as_slice(),
            )
        };
        let add_lin = |w: &mut Vector6<f64>, f: &Vector3<f64>| {
            w[0] += f.x;
            w[1] += f.y;
            w[2] += f.z;
        };

        for (index, (e, p)) in s.elements.iter().zip(params.iter()).enumerate() {
            if !active.get(index).copied().unwrap_or(true) {
                continue;
            }
            let mut outcome = ElementOutcome::default();
            let wrong = || ControlError::WrongParams {
                index,
                expected: e.kind.kind_name(),
                got: p.kind_name(),
            };
            match (&e.kind, p) {
                (ElementKind::Cartesian { frame, element }, ElementParams::Cartesian(p)) => {
                    let twist = frame_twist(*frame);
                    let (w, c) = element.calc_wrench(p, &frames[*frame].pose, &twist);
                    frame_wrench[*frame] += w;
                    outcome.clamped = c;
                }
                (ElementKind::Joint { chain, element }, ElementParams::Joint(p)) => {
                    let n = s.chains[*chain].dofs.len();
                    let out = &mut scratch.as_mut_slice()[..n];
                    outcome.clamped = element.calc_torques(
                        p,
                        chain_q[*chain].as_slice(),
                        chain_qdot[*chain].as_slice(),
                        out,
                    );
                    chain_tau[*chain]
                        .as_mut_slice()
                        .iter_mut()
                        .zip(out.iter())
                        .for_each(|(t, o)| *t += *o);
                }
                (
                    ElementKind::TwoFrame {
                        frame_a,
                        frame_b,
                        element,
                    },
                    ElementParams::TwoFrame(p),
                ) => {
                    let (ta, tb) = (frame_twist(*frame_a), frame_twist(*frame_b));
                    let pa = frames[*frame_a].pose.translation.vector;
                    let pb = frames[*frame_b].pose.translation.vector;
                    let va = ta.fixed_rows::<3>(0).into_owned();
                    let vb = tb.fixed_rows::<3>(0).into_owned();
                    let (f, c) = element.calc_force(p, &pa, &va, &pb, &vb);
                    add_lin(&mut frame_wrench[*frame_a], &f);
                    add_lin(&mut frame_wrench[*frame_b], &-f);
                    outcome.clamped = c;
                }
                (ElementKind::Field { frame, element }, ElementParams::Field(p)) => {
                    let t = frame_twist(*frame);
                    let pos = frames[*frame].pose.translation.vector;
                    let (f, c) = element.calc_force(p, &pos, &t.fixed_rows::<3>(0).into_owned());
                    add_lin(&mut frame_wrench[*frame], &f);
                    outcome.clamped = c;
                }
                (
                    ElementKind::NullspaceProjection { frame, element },
                    ElementParams::NullspaceProjection(p),
                ) => {
                    let chain = s.frames[*frame].chain;
                    let n = element.num_dof();
                    let out = &mut scratch.as_mut_slice()[..n];
                    outcome = element.calc_torques(
                        p,
                        &frames[*frame].jacobian.fixed_rows::<6>(0),
                        chain_q[chain].as_slice(),
                        chain_qdot[chain].as_slice(),
                        out,
                    );
                    chain_tau[chain]
                        .as_mut_slice()
                        .iter_mut()
                        .zip(out.iter())
                        .for_each(|(t, o)| *t += *o);
                }
                (
                    ElementKind::ImpedanceNullspace { frame, element },
                    ElementParams::ImpedanceNullspace(p),
                ) => {
                    let chain = s.frames[*frame].chain;
                    let n = element.num_dof();
                    let out = &mut scratch.as_mut_slice()[..n];
                    outcome = element.calc_torques(
                        p,
                        &frames[*frame].jacobian.fixed_rows::<6>(0),
                        chain_q[chain].as_slice(),
                        chain_qdot[chain].as_slice(),
                        out,
                    );
                    chain_tau[chain]
                        .as_mut_slice()
                        .iter_mut()
                        .zip(out.iter())
                        .for_each(|(t, o)| *t += *o);
                }
                (
                    ElementKind::InertiaShaping { frame, element },
                    ElementParams::InertiaShaping(p),
                ) => {
                    let chain = s.frames[*frame].chain;
                    let n = s.chains[chain].dofs.len();
                    let fs = &frames[*frame];
                    let inputs = InertiaInputs {
                        mass_matrix: &dynamics[chain].mass_matrix,
                        bias: Some(dynamics[chain].bias.as_slice()),
                        jdot_qdot: Some(fs.jdot_qdot),
                        wrench_ext: fs.wrench_ext,
                    };
                    let out = &mut scratch.as_mut_slice()[..n];
                    outcome = element.calc_torques(
                        p,
                        &fs.pose,
                        &fs.jacobian.fixed_rows::<6>(0),
                        chain_qdot[chain].as_slice(),
                        &inputs,
                        out,
                    );
                    chain_tau[chain]
                        .as_mut_slice()
                        .iter_mut()
                        .zip(out.iter())
                        .for_each(|(t, o)| *t += *o);
                }
                _ => return Err(wrong()),
            }
            if outcome.clamped {
                counts.element[index] += 1;
                report.num_clamped += 1;
            }
            if outcome.degenerate {
                counts.degenerate[index] += 1;
                report.num_degenerate += 1;
            }
        }

        // Sum saturation per frame, then Jᵀ w into the frame's chain.
        for (fi, f) in s.frames.iter().enumerate() {
            let w = &mut frame_wrench[fi];
            if let Some(l) = &f.limit
                && l.apply(w)
            {
                counts.frame[fi] += 1;
                report.num_clamped += 1;
            }
            add_jacobian_transpose(
                &frames[fi].jacobian.fixed_rows::<6>(0),
                w,
                chain_tau[f.chain].as_mut_slice(),
            );
        }

        // Scatter into the robot vector (chains may share joints: contributions add).
        tau.fill(0.0);
        for (ci, ch) in s.chains.iter().enumerate() {
            for (k, d) in ch.dofs.iter().enumerate() {
                tau[*d] += chain_tau[ci][k];
            }
        }

        // A NaN or infinite state or parameter must never reach the robot.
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

        // Robot-level saturation.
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
        Ok(report)
    }
}
