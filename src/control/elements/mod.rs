//! Impedance elements: one module per kind (its parameters, gains, control law and size checks), the shared frame helpers, and the registry that lists the kinds once.
//!
//! A kind is a type implementing [`ElementLaw`] (what it is, where it acts, how it checks its
//! sizes and what torque it adds in a tick) whose parameters implement [`Gains`] (read, write and
//! interpolate the stiffness and damping a phase change blends). The list of kinds in
//! `src/kinds.rs` expands here into the module declarations, [`ElementKind`] (an element and
//! where it acts), [`ElementParams`] (its per-tick parameters) and the one dispatch match the
//! controller uses.
//!
//! Adding a kind: write `control/elements/<kind>.rs` (the law and its `impl ElementLaw`) and
//! add its row to `src/kinds.rs`.

/// Implements [`Gains`] for parameters whose gains are two fields: `f64`s (as 1×1 matrices) or
/// `Matrix6`s (as 6×6), e.g. `impl_gains!(scalar FieldParams: stiffness, damping)`.
macro_rules! impl_gains {
    (scalar $T:ty: $($k:ident).+, $($b:ident).+) => {
        impl $crate::control::elements::Gains for $T {
            fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
                (
                    DMatrix::from_element(1, 1, self.$($k).+),
                    DMatrix::from_element(1, 1, self.$($b).+),
                )
            }

            fn read_gains_into(&self, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
                (k[(0, 0)], b[(0, 0)]) = (self.$($k).+, self.$($b).+);
            }

            fn write_interpolated(
                &mut self,
                from: (&DMatrix<f64>, &DMatrix<f64>),
                to: (&DMatrix<f64>, &DMatrix<f64>),
                s: f64,
            ) {
                self.$($k).+ = from.0[(0, 0)] + (to.0[(0, 0)] - from.0[(0, 0)]) * s;
                self.$($b).+ = from.1[(0, 0)] + (to.1[(0, 0)] - from.1[(0, 0)]) * s;
            }
        }
    };
    (matrix $T:ty: $($k:ident).+, $($b:ident).+) => {
        impl $crate::control::elements::Gains for $T {
            fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
                let (k, b) = (&self.$($k).+, &self.$($b).+);
                (
                    DMatrix::from_iterator(k.nrows(), k.ncols(), k.iter().copied()),
                    DMatrix::from_iterator(b.nrows(), b.ncols(), b.iter().copied()),
                )
            }

            fn read_gains_into(&self, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
                k.iter_mut().zip(self.$($k).+.iter()).for_each(|(o, v)| *o = *v);
                b.iter_mut().zip(self.$($b).+.iter()).for_each(|(o, v)| *o = *v);
            }

            fn write_interpolated(
                &mut self,
                from: (&DMatrix<f64>, &DMatrix<f64>),
                to: (&DMatrix<f64>, &DMatrix<f64>),
                s: f64,
            ) {
                $crate::control::elements::lerp_into(self.$($k).+.iter_mut(), from.0, to.0, s);
                $crate::control::elements::lerp_into(self.$($b).+.iter_mut(), from.1, to.1, s);
            }
        }
    };
}

#[cfg(test)]
mod tests;

use super::controller::{ChainDynamics, ChainSpec, FrameSpec, FrameState};
use super::error::ControlError;
use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix, Matrix6, Storage, U6, UnitQuaternion, Vector3,
    Vector6,
};

/// Which operational-space coordinates a task uses, in the order `x, y, z, rx, ry, rz`
/// (rows of the LOCAL_WORLD_ALIGNED Jacobian). A planar arm uses `x,y` or `x,y,rz`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskAxes(pub [bool; 6]);

impl TaskAxes {
    /// All six axes.
    pub const ALL: TaskAxes = TaskAxes([true; 6]);
    /// Axis names in row order.
    pub const NAMES: [&'static str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

    /// Reads a comma-separated list such as `x,y,rz`.
    pub fn parse(text: &str) -> Result<Self, ControlError> {
        let mut axes = [false; 6];
        for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match Self::NAMES.iter().position(|n| *n == name) {
                Some(i) => axes[i] = true,
                None => return Err(ControlError::BadAxis(name.to_string())),
            }
        }
        if axes.iter().any(|a| *a) {
            Ok(TaskAxes(axes))
        } else {
            Err(ControlError::BadAxis(text.to_string()))
        }
    }

    /// How many axes are used (the task dimension m).
    pub fn num_axes(&self) -> usize {
        self.0.iter().filter(|a| **a).count()
    }
}

/// What the damper of a spring-damper acts against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DampingRef {
    /// Against mechanical ground: `−B·ẋ` (Eqns 1.9, 4.1); the reference velocity is ignored, so the reference need not be differentiable.
    #[default]
    Ground,
    /// Against the reference: `B·(ẋ₀ − ẋ)` (Eqns 1.6, 2.5), using the reference twist.
    Reference,
}

/// The frame twist `J·q̇` (`[v; ω]`, LOCAL_WORLD_ALIGNED).
pub fn calc_twist<S: Storage<f64, U6, Dyn>>(
    j: &Matrix<f64, U6, Dyn, S>,
    qdot: &[f64],
) -> Vector6<f64> {
    let mut v = Vector6::zeros();
    for (c, qd) in qdot.iter().enumerate().take(j.ncols()) {
        v += j.column(c) * *qd;
    }
    v
}

/// Adds `Jᵀ·w` into `tau` (one entry per Jacobian column).
pub fn add_jacobian_transpose<S: Storage<f64, U6, Dyn>>(
    j: &Matrix<f64, U6, Dyn, S>,
    w: &Vector6<f64>,
    tau: &mut [f64],
) {
    for (c, t) in tau.iter_mut().enumerate().take(j.ncols()) {
        *t += j.column(c).dot(w);
    }
}

/// Orientation error of `current` relative to `reference` from the quaternion
/// `δ = q₀ ⊗ q⁻¹` (Caccavale et al.): `2·sgn(η)·ε`, expressed in the base frame. For small
/// errors it equals the rotation vector (axis · angle), so a rotational stiffness in N·m/rad
/// gives the expected torque; it is zero at equal orientations and unchanged by flipping the
/// sign of either quaternion.
pub fn calc_orientation_error(
    reference: &UnitQuaternion<f64>,
    current: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let d = reference.quaternion() * current.quaternion().conjugate();
    let s = if d.w < 0.0 { -2.0 } else { 2.0 };
    d.imag() * s
}

/// The pose error `[p₀ − p; orientation error]` used by the Cartesian spring.
pub fn calc_pose_error(reference: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = reference.translation.vector - current.translation.vector;
    let dr = calc_orientation_error(&reference.rotation, &current.rotation);
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn check_matrix6(what: &str, m: &Matrix6<f64>) -> Result<(), ControlError> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err(ControlError::BadValue {
            what: what.to_string(),
            value: f64::NAN,
        });
    }
    let asym = (m - m.transpose()).amax();
    if asym > 1e-9 * (1.0 + m.amax()) {
        return Err(ControlError::BadValue {
            what: format!("{what} (not symmetric, largest asymmetry)"),
            value: asym,
        });
    }
    Ok(())
}

/// What happened in one evaluation of an element.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ElementOutcome {
    /// Its own saturation clamped.
    pub clamped: bool,
    /// A decomposition failed or a matrix was singular and a documented fallback was used.
    pub degenerate: bool,
}

// ---------------------------------------------------------------------------------------------
// What a kind implements

/// The controller's layout as an element sees it when it checks its indices and sizes.
#[derive(Clone, Copy, Debug)]
pub struct Layout<'a> {
    pub chains: &'a [ChainSpec],
    pub frames: &'a [FrameSpec],
}

impl Layout<'_> {
    /// The joint count of chain `c`, or an index error.
    pub fn chain_dofs(&self, c: usize) -> Result<usize, ControlError> {
        self.chains
            .get(c)
            .map(|ch| ch.dofs.len())
            .ok_or_else(|| bad_index("chain", c, self.chains.len()))
    }

    /// The chain of frame `f`, or an index error.
    pub fn frame_chain(&self, f: usize) -> Result<usize, ControlError> {
        self.frames
            .get(f)
            .map(|fr| fr.chain)
            .ok_or_else(|| bad_index("frame", f, self.frames.len()))
    }

    /// The joint count of the chain frame `f` is on, or an index error.
    pub fn frame_dofs(&self, f: usize) -> Result<usize, ControlError> {
        self.chain_dofs(self.frame_chain(f)?)
    }
}

pub(crate) fn bad_index(what: &str, index: usize, count: usize) -> ControlError {
    ControlError::BadIndex {
        what: what.to_string(),
        index,
        count,
    }
}

/// The per-tick inputs every element reads (set by the caller, gathered per chain).
#[derive(Clone, Copy, Debug)]
pub struct TickInputs<'a> {
    pub layout: Layout<'a>,
    pub frames: &'a [FrameState],
    pub dynamics: &'a [ChainDynamics],
    pub chain_q: &'a [DVector<f64>],
    pub chain_qdot: &'a [DVector<f64>],
}

impl TickInputs<'_> {
    /// The chain frame `f` is on (indices were checked when the controller was built).
    pub fn frame_chain(&self, f: usize) -> usize {
        self.layout.frames[f].chain
    }

    /// The twist `J·q̇` of frame `f`.
    pub fn frame_twist(&self, f: usize) -> Vector6<f64> {
        calc_twist(
            &self.frames[f].jacobian.fixed_rows::<6>(0),
            self.chain_qdot[self.frame_chain(f)].as_slice(),
        )
    }
}

/// One tick as an element sees it: the inputs, and the sums it adds into (per-frame wrenches,
/// mapped by `Jᵀ` after the frame's saturation, and per-chain torques).
#[derive(Debug)]
pub struct Tick<'a> {
    pub input: TickInputs<'a>,
    pub frame_wrench: &'a mut [Vector6<f64>],
    pub chain_tau: &'a mut [DVector<f64>],
    /// Workspace of the longest chain's length.
    pub scratch: &'a mut DVector<f64>,
}

impl Tick<'_> {
    /// Adds a wrench to frame `f`'s sum.
    pub fn add_wrench(&mut self, f: usize, w: &Vector6<f64>) {
        self.frame_wrench[f] += w;
    }

    /// Adds a force (no torque) to frame `f`'s sum.
    pub fn add_force(&mut self, f: usize, force: &Vector3<f64>) {
        let w = &mut self.frame_wrench[f];
        w[0] += force.x;
        w[1] += force.y;
        w[2] += force.z;
    }

    /// Runs `law` on an `n`-long slice of the workspace and adds the result into chain `chain`'s torques.
    pub fn add_chain_torques(
        &mut self,
        chain: usize,
        n: usize,
        law: impl FnOnce(&TickInputs<'_>, &mut [f64]) -> ElementOutcome,
    ) -> ElementOutcome {
        let out = &mut self.scratch.as_mut_slice()[..n];
        let outcome = law(&self.input, out);
        self.chain_tau[chain]
            .as_mut_slice()
            .iter_mut()
            .zip(out.iter())
            .for_each(|(t, o)| *t += *o);
        outcome
    }
}

/// An element kind's law: its name, where it acts, its checks, the torque it adds per tick, and
/// what the runtime asks of it (its references, force feedback, task stiffness).
///
/// No item has a default, so a kind answers every question the runtime asks. A kind that
/// answers them all compiles:
///
/// ```
/// use imp::control::elements::{
///     CartesianParams, ElementLaw, ElementOutcome, ForceTrackingParams, JointReference, Layout,
///     Tick, WrenchParams,
/// };
/// use imp::control::ControlError;
/// use nalgebra::Matrix6;
///
/// /// A push at a frame.
/// struct Push;
///
/// impl ElementLaw for Push {
///     const NAME: &'static str = "push";
///     type At = usize;
///     type Params = WrenchParams;
///     const FORCE_FEEDBACK: bool = false;
///     fn validate(&self, f: usize, l: &Layout<'_>) -> Result<(), ControlError> {
///         l.frame_dofs(f).map(|_| ())
///     }
///     fn check_params(&self, _: usize, _: &Layout<'_>, _: &WrenchParams) -> Result<(), ControlError> {
///         Ok(())
///     }
///     fn check_sizes(&self, _: usize, _: &Layout<'_>, _: &WrenchParams) -> Result<(), ControlError> {
///         Ok(())
///     }
///     fn apply(&self, f: usize, p: &WrenchParams, tick: &mut Tick<'_>) -> ElementOutcome {
///         tick.add_wrench(f, &p.wrench);
///         ElementOutcome::default()
///     }
///     fn pose_impedance(_: &WrenchParams) -> Option<&CartesianParams> {
///         None
///     }
///     fn pose_impedance_mut(_: &mut WrenchParams) -> Option<&mut CartesianParams> {
///         None
///     }
///     fn joint_reference_mut(_: &mut WrenchParams) -> Option<JointReference<'_>> {
///         None
///     }
///     fn task_stiffness(_: &WrenchParams) -> Option<&Matrix6<f64>> {
///         None
///     }
///     fn reflected_task_stiffness_mut(_: &mut WrenchParams) -> Option<&mut Matrix6<f64>> {
///         None
///     }
///     fn force_tracking_mut(_: &mut WrenchParams) -> Option<&mut ForceTrackingParams> {
///         None
///     }
/// }
/// ```
///
/// One that leaves out an answer (here, its joint reference) does not:
///
/// ```compile_fail,E0046
/// use imp::control::elements::{
///     CartesianParams, ElementLaw, ElementOutcome, ForceTrackingParams, Layout, Tick,
///     WrenchParams,
/// };
/// use imp::control::ControlError;
/// use nalgebra::Matrix6;
///
/// /// A push at a frame.
/// struct Push;
///
/// impl ElementLaw for Push {
///     const NAME: &'static str = "push";
///     type At = usize;
///     type Params = WrenchParams;
///     const FORCE_FEEDBACK: bool = false;
///     fn validate(&self, f: usize, l: &Layout<'_>) -> Result<(), ControlError> {
///         l.frame_dofs(f).map(|_| ())
///     }
///     fn check_params(&self, _: usize, _: &Layout<'_>, _: &WrenchParams) -> Result<(), ControlError> {
///         Ok(())
///     }
///     fn check_sizes(&self, _: usize, _: &Layout<'_>, _: &WrenchParams) -> Result<(), ControlError> {
///         Ok(())
///     }
///     fn apply(&self, f: usize, p: &WrenchParams, tick: &mut Tick<'_>) -> ElementOutcome {
///         tick.add_wrench(f, &p.wrench);
///         ElementOutcome::default()
///     }
///     fn pose_impedance(_: &WrenchParams) -> Option<&CartesianParams> {
///         None
///     }
///     fn pose_impedance_mut(_: &mut WrenchParams) -> Option<&mut CartesianParams> {
///         None
///     }
///     fn task_stiffness(_: &WrenchParams) -> Option<&Matrix6<f64>> {
///         None
///     }
///     fn reflected_task_stiffness_mut(_: &mut WrenchParams) -> Option<&mut Matrix6<f64>> {
///         None
///     }
///     fn force_tracking_mut(_: &mut WrenchParams) -> Option<&mut ForceTrackingParams> {
///         None
///     }
/// }
/// ```
pub trait ElementLaw {
    /// The kind's name, one per kind, as in error messages.
    const NAME: &'static str;
    /// Where it acts: a frame or chain index (`usize`) or two frame indices.
    type At: Copy;
    /// Its per-tick parameters.
    type Params: Gains;
    /// Checks its indices and its own limit against the layout (when the controller is built).
    fn validate(&self, at: Self::At, layout: &Layout<'_>) -> Result<(), ControlError>;
    /// Checks a parameter set: sizes and values (when parameters are set).
    fn check_params(
        &self,
        at: Self::At,
        layout: &Layout<'_>,
        p: &Self::Params,
    ) -> Result<(), ControlError>;
    /// The size checks of [`ElementLaw::check_params`] only; allocation-free (every tick).
    fn check_sizes(
        &self,
        at: Self::At,
        layout: &Layout<'_>,
        p: &Self::Params,
    ) -> Result<(), ControlError>;
    /// Adds its wrench or torques into the tick's sums. Allocates nothing.
    fn apply(&self, at: Self::At, p: &Self::Params, tick: &mut Tick<'_>) -> ElementOutcome;

    // What the runtime asks of the kind. None of these has a default, so that a new kind
    // answers each one (an `impl` without one does not compile) instead of falling through.

    /// Whether its law reads force feedback (J̇q̇, the plant's chain dynamics and the measured
    /// tip wrench), which the runtime then computes every tick.
    const FORCE_FEEDBACK: bool;
    /// The Cartesian impedance whose pose reference and twist the sequencer writes every tick
    /// (`None`: the kind follows no pose reference). The trace's `x0` columns and the recorded
    /// TF references show it.
    fn pose_impedance(p: &Self::Params) -> Option<&CartesianParams>;
    /// See [`ElementLaw::pose_impedance`].
    fn pose_impedance_mut(p: &mut Self::Params) -> Option<&mut CartesianParams>;
    /// The joint reference the sequencer writes every tick (`None`: the kind follows no joint
    /// reference).
    fn joint_reference_mut(p: &mut Self::Params) -> Option<JointReference<'_>>;
    /// The stiffness of the task this element holds, which an impedance-based nullspace term
    /// on the same arm reflects (`None`: it is no such task).
    fn task_stiffness(p: &Self::Params) -> Option<&Matrix6<f64>>;
    /// Where the kind takes the current [`ElementLaw::task_stiffness`] of the first task on
    /// its arm, every tick (`None`: it reflects none). Compile pairs it with that element and
    /// rejects it when its arm has none.
    fn reflected_task_stiffness_mut(p: &mut Self::Params) -> Option<&mut Matrix6<f64>>;
    /// The force-tracking state the sequencer steps every tick from the sensed tip force,
    /// moving the reference of the element it names (`None`: the kind tracks no force).
    fn force_tracking_mut(p: &mut Self::Params) -> Option<&mut ForceTrackingParams>;
}

/// A kind's joint reference, as the sequencer writes it.
#[derive(Debug)]
pub struct JointReference<'a> {
    /// Reference joint positions q₀ (rad).
    pub position: &'a mut DVector<f64>,
    /// Reference joint velocities q̇₀ (rad/s), where the law has them.
    pub velocity: Option<&'a mut DVector<f64>>,
}

/// The stiffness and damping of a parameter set, as matrices (6×6 Cartesian, n×n joint, 1×1
/// scalar, 0×0 for none), which a phase change blends linearly.
pub trait Gains {
    /// The current gains (allocates; used when a schedule is built).
    fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>);
    /// Copies the current gains into matrices of the shape [`Gains::gains`] gives. Allocates nothing.
    fn read_gains_into(&self, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>);
    /// Writes `from + (to − from)·s` into the gains, elementwise. Allocates nothing.
    fn write_interpolated(
        &mut self,
        from: (&DMatrix<f64>, &DMatrix<f64>),
        to: (&DMatrix<f64>, &DMatrix<f64>),
        s: f64,
    );
}

/// `out = a + (b − a)·s`, elementwise over any two same-length matrices.
pub(crate) fn lerp_into<'a>(
    out: impl Iterator<Item = &'a mut f64>,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    s: f64,
) {
    for (o, (x, y)) in out.zip(a.iter().zip(b.iter())) {
        *o = x + (y - x) * s;
    }
}

// ---------------------------------------------------------------------------------------------
// The registry

/// Generates [`ElementKind`], [`ElementParams`] and their one dispatch from a list of
/// `Variant { where-fields } => law type`.
macro_rules! element_kinds {
    (mods: $($m:ident),+; $( $(#[$doc:meta])* $V:ident { $($at:ident),+ } => $Law:ty; )+) => {
        $( mod $m; pub use $m::*; )+

        /// One element and where it acts (one variant per kind, listed in `src/kinds.rs`).
        #[allow(clippy::large_enum_variant)] // stored once per element; boxing would only add indirection
        #[derive(Clone, Debug, PartialEq)]
        pub enum ElementKind {
            $( $(#[$doc])* $V { $($at: usize,)+ element: $Law }, )+
        }

        /// Per-tick parameters, one per element, of the matching kind.
        #[allow(clippy::large_enum_variant)] // kept inline so a tick reads them without pointer chasing
        #[derive(Clone, Debug, PartialEq)]
        pub enum ElementParams {
            $( $(#[$doc])* $V(<$Law as ElementLaw>::Params), )+
        }

        /// The names of all kinds, in registry order.
        pub const KIND_NAMES: &[&str] = &[$( <$Law as ElementLaw>::NAME, )+];

        #[allow(unused_parens)] // `($(*$at),+)` is a plain index for one field, a tuple for two
        impl ElementKind {
            /// The kind's name, as used in error messages.
            pub fn kind_name(&self) -> &'static str {
                match self {
                    $( ElementKind::$V { .. } => <$Law as ElementLaw>::NAME, )+
                }
            }

            /// [`ElementLaw::validate`] of this element.
            pub fn validate(&self, layout: &Layout<'_>) -> Result<(), ControlError> {
                match self {
                    $( ElementKind::$V { element, $($at,)+ } => <$Law as ElementLaw>::validate(element, ($(*$at),+), layout), )+
                }
            }

            fn wrong(&self, index: usize, p: &ElementParams) -> ControlError {
                ControlError::WrongParams {
                    index,
                    expected: self.kind_name(),
                    got: p.kind_name(),
                }
            }

            /// [`ElementLaw::check_params`], after checking that `p` is of this kind.
            pub fn check_params(
                &self,
                index: usize,
                layout: &Layout<'_>,
                p: &ElementParams,
            ) -> Result<(), ControlError> {
                match (self, p) {
                    $( (ElementKind::$V { element, $($at,)+ }, ElementParams::$V(p)) => {
                        <$Law as ElementLaw>::check_params(element, ($(*$at),+), layout, p)
                    } )+
                    _ => Err(self.wrong(index, p)),
                }
            }

            /// [`ElementLaw::check_sizes`], after checking that `p` is of this kind.
            pub fn check_sizes(
                &self,
                index: usize,
                layout: &Layout<'_>,
                p: &ElementParams,
            ) -> Result<(), ControlError> {
                match (self, p) {
                    $( (ElementKind::$V { element, $($at,)+ }, ElementParams::$V(p)) => {
                        <$Law as ElementLaw>::check_sizes(element, ($(*$at),+), layout, p)
                    } )+
                    _ => Err(self.wrong(index, p)),
                }
            }

            /// [`ElementLaw::apply`], after checking that `p` is of this kind.
            pub fn apply(
                &self,
                index: usize,
                p: &ElementParams,
                tick: &mut Tick<'_>,
            ) -> Result<ElementOutcome, ControlError> {
                match (self, p) {
                    $( (ElementKind::$V { element, $($at,)+ }, ElementParams::$V(p)) => {
                        Ok(<$Law as ElementLaw>::apply(element, ($(*$at),+), p, tick))
                    } )+
                    _ => Err(self.wrong(index, p)),
                }
            }
        }

        impl ElementParams {
            pub fn kind_name(&self) -> &'static str {
                match self {
                    $( ElementParams::$V(_) => <$Law as ElementLaw>::NAME, )+
                }
            }

            /// [`ElementLaw::FORCE_FEEDBACK`] of this element's kind.
            pub fn needs_force_feedback(&self) -> bool {
                match self {
                    $( ElementParams::$V(_) => <$Law as ElementLaw>::FORCE_FEEDBACK, )+
                }
            }

            /// [`ElementLaw::pose_impedance`].
            pub fn pose_impedance(&self) -> Option<&CartesianParams> {
                match self {
                    $( ElementParams::$V(p) => <$Law as ElementLaw>::pose_impedance(p), )+
                }
            }

            /// [`ElementLaw::pose_impedance_mut`].
            pub fn pose_impedance_mut(&mut self) -> Option<&mut CartesianParams> {
                match self {
                    $( ElementParams::$V(p) => <$Law as ElementLaw>::pose_impedance_mut(p), )+
                }
            }

            /// [`ElementLaw::joint_reference_mut`].
            pub fn joint_reference_mut(&mut self) -> Option<JointReference<'_>> {
                match self {
                    $( ElementParams::$V(p) => <$Law as ElementLaw>::joint_reference_mut(p), )+
                }
            }

            /// [`ElementLaw::task_stiffness`].
            pub fn task_stiffness(&self) -> Option<&Matrix6<f64>> {
                match self {
                    $( ElementParams::$V(p) => <$Law as ElementLaw>::task_stiffness(p), )+
                }
            }

            /// [`ElementLaw::force_tracking_mut`].
            pub fn force_tracking_mut(&mut self) -> Option<&mut ForceTrackingParams> {
                match self {
                    $( ElementParams::$V(p) => <$Law as ElementLaw>::force_tracking_mut(p), )+
                }
            }

            /// [`ElementLaw::reflected_task_stiffness_mut`].
            pub fn reflected_task_stiffness_mut(&mut self) -> Option<&mut Matrix6<f64>> {
                match self {
                    $( ElementParams::$V(p) => {
                        <$Law as ElementLaw>::reflected_task_stiffness_mut(p)
                    } )+
                }
            }
        }

        impl Gains for ElementParams {
            fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
                match self {
                    $( ElementParams::$V(p) => p.gains(), )+
                }
            }

            fn read_gains_into(&self, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
                match self {
                    $( ElementParams::$V(p) => p.read_gains_into(k, b), )+
                }
            }

            fn write_interpolated(
                &mut self,
                from: (&DMatrix<f64>, &DMatrix<f64>),
                to: (&DMatrix<f64>, &DMatrix<f64>),
                s: f64,
            ) {
                match self {
                    $( ElementParams::$V(p) => p.write_interpolated(from, to, s), )+
                }
            }
        }
    };
}

// The kinds, listed in src/kinds.rs.
crate::kinds::control_kinds!(element_kinds);
