//! The immutable schedule a checked program compiles to: the composed controller bound to the robot model, per-element initial parameters and references, and the phases with their actions, all keeping their script spans.

use super::trajectory::{Oscillation as OscSpec, Profile as TrajProfile, RefState, Segment};
use crate::check::program::{
    self as prog, Action, ArmId, Condition, DampingMode, ElementId, JointRef, LimitKind,
    LimitTarget, LimitValue, MoveTarget, ObjectKind, PoseRef, Program, RefBase, Timing,
};
use crate::control::{
    CartesianParams, CartesianSpringDamper, ChainSpec, Clamp3, ControlData, Controller,
    ControllerSpec, DampingRef, ElementKind as CKind, ElementParams, ElementSpec, FieldParams,
    FieldShape, FrameSpec, ImpedanceNullspace, ImpedanceNullspaceParams, JointParams,
    JointSpringDamper, NullspaceProjection, PinvThreshold, RateLimit, RobotBinding, SingularFill,
    TaskAxes, TorqueClamp, TwoFrameParams, TwoFrameSpring, UnilateralField, WrenchLimit,
};
use crate::diagnostics::{Diagnostic, SourceFile};
use crate::model::{Chain, Model};
use crate::span::Span;
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6,
};
use std::sync::Arc;

/// One arm of the schedule: a model chain and the controller chain and frame slot of its tip.
#[derive(Clone, Debug)]
pub struct ArmPlan {
    pub name: String,
    pub span: Span,
    pub tip: String,
    pub chain: Chain,
    /// Index of the arm's chain in the controller (equal to the arm index).
    pub control_chain: usize,
    /// Frame slot of the arm's tip in the controller.
    pub tip_slot: usize,
}

/// How an element's reference is produced each tick.
#[derive(Clone, Debug, PartialEq)]
pub enum RefPlan {
    /// A Cartesian reference, set when the element is switched on.
    Pose(PoseRef),
    /// A joint reference.
    Joint(JointRef),
    /// The element has no reference of its own (springs between frames, walls, fields).
    None,
}

/// One element of the schedule.
#[derive(Clone, Debug)]
pub struct ElementPlan {
    pub name: String,
    pub span: Span,
    pub arm: Option<usize>,
    /// Parameters at the start of the task (references are filled in when it is switched on).
    pub initial: ElementParams,
    pub reference: RefPlan,
    /// Whether the element is on from the task's start. Elements are off until a phase `add`s
    /// them (the checker's `imp::inactive-element` lint follows the same rule).
    pub initially_active: bool,
    /// The Cartesian element whose stiffness an impedance-based nullspace reflects.
    pub task_stiffness_from: Option<usize>,
}

/// One phase: how it ends and what it does, in script order.
#[derive(Clone, Debug)]
pub struct PhasePlan {
    pub name: String,
    pub span: Span,
    pub duration: Option<f64>,
    pub until: Option<crate::span::Spanned<Condition>>,
    pub timeout: Option<f64>,
    pub actions: Vec<crate::span::Spanned<Action>>,
}

/// The compiled task: immutable, shared by every backend.
#[derive(Clone, Debug)]
pub struct Schedule {
    pub source: Arc<SourceFile>,
    pub task_name: String,
    pub rate_hz: f64,
    pub arms: Vec<ArmPlan>,
    /// The composed controllers: the task's, then one per phase whose limits change, all of
    /// the same layout (they differ only in their limits).
    pub controllers: Vec<Controller>,
    /// Which of `controllers` runs in each phase.
    pub phase_controller: Vec<usize>,
    pub binding: RobotBinding,
    pub elements: Vec<ElementPlan>,
    pub phases: Vec<PhasePlan>,
    pub probes: Vec<prog::Probe>,
    pub objects: Vec<prog::SceneObject>,
    /// Elements in an order where every followed reference comes before its followers.
    pub ref_order: Vec<usize>,
    pub max_waypoints: usize,
}

fn err(
    code: &'static str,
    span: Span,
    msg: impl Into<String>,
    src: &Arc<SourceFile>,
) -> Diagnostic {
    Diagnostic::error(code, msg)
        .with_label(span, "")
        .with_source(src.clone())
}

/// The limits in force: frame and element saturations, joint torque and torque-rate limits.
#[derive(Clone)]
struct LimitSet {
    frames: Vec<FrameSpec>,
    specs: Vec<ElementSpec>,
    joint_limits: Vec<f64>,
    rate_limit: Option<RateLimit>,
}

/// Sets the force or torque part (by `l.kind`) of a wrench limit, leaving the other part.
fn set_wrench_limit(limit: &mut Option<WrenchLimit>, l: &prog::Limit) -> Result<(), String> {
    let force = l.kind == LimitKind::Force;
    let c = clamp3(&l.value, if force { "force" } else { "torque" })?;
    let wl = limit.get_or_insert_with(WrenchLimit::default);
    if force {
        wl.force = Some(c)
    } else {
        wl.torque = Some(c)
    }
    Ok(())
}

impl LimitSet {
    /// The controller spec of `chains` with these limits.
    fn into_spec(self, num_dof: usize, chains: Vec<ChainSpec>) -> ControllerSpec {
        ControllerSpec {
            num_dof,
            chains,
            frames: self.frames,
            elements: self.specs,
            torque_limit: None,
            joint_limits: self
                .joint_limits
                .iter()
                .any(|v| v.is_finite())
                .then_some(self.joint_limits),
            rate_limit: self.rate_limit,
        }
    }

    /// Puts limit `l` in force: it replaces an earlier limit of the same kind on the same
    /// target; joint torque limits stay within the URDF's `effort`.
    fn apply(
        &mut self,
        l: &prog::Limit,
        arms: &[ArmPlan],
        chains: &[ChainSpec],
        effort: &[f64],
        dt: f64,
    ) -> Result<(), String> {
        let LimitSet {
            frames,
            specs,
            joint_limits,
            rate_limit,
        } = self;
        let per_joint = |a: ArmId, what: &str| -> Result<(Vec<usize>, Vec<f64>), String> {
            let dofs = arms[a.0].chain.dofs().to_vec();
            let values = match &l.value {
                LimitValue::Norm(m) => vec![*m; dofs.len()],
                LimitValue::PerAxis(v) => v.iter().copied().collect(),
            };
            if values.len() != dofs.len() {
                return Err(format!(
                    "arm `{}` has {} joints, the {what} gives {}",
                    arms[a.0].name,
                    dofs.len(),
                    values.len()
                ));
            }
            Ok((dofs, values))
        };
        match (l.kind, l.target) {
            (LimitKind::Force | LimitKind::Torque, LimitTarget::Sum(a)) => {
                set_wrench_limit(&mut frames[arms[a.0].tip_slot].limit, l)?
            }
            (LimitKind::JointTorque, LimitTarget::Arm(a)) => {
                let (dofs, values) = per_joint(a, "limit")?;
                for (d, m) in dofs.into_iter().zip(values) {
                    joint_limits[d] = effort[d].min(m);
                }
            }
            (LimitKind::JointTorqueRate, LimitTarget::Arm(a)) => {
                let (dofs, values) = per_joint(a, "rate limit")?;
                let rl = rate_limit
                    .get_or_insert_with(|| RateLimit::uniform(effort.len(), f64::INFINITY));
                for (d, m) in dofs.into_iter().zip(values) {
                    rl.max_step[d] = m * dt;
                }
            }
            (_, LimitTarget::Element(ElementId(e))) => {
                let Some(spec) = specs.get_mut(e) else {
                    return Ok(());
                };
                match (&mut spec.kind, l.kind) {
                    (CKind::Cartesian { element, .. }, LimitKind::Force | LimitKind::Torque) => {
                        set_wrench_limit(&mut element.limit, l)?
                    }
                    (CKind::TwoFrame { element, .. }, LimitKind::Force) => {
                        element.limit = Some(clamp3(&l.value, "force")?)
                    }
                    (CKind::Field { element, .. }, LimitKind::Force) => {
                        element.limit = Some(clamp3(&l.value, "force")?)
                    }
                    (CKind::Joint { element, chain }, LimitKind::JointTorque) => {
                        let n = chains[*chain].dofs.len();
                        element.limit = Some(torque_clamp(&l.value, n)?)
                    }
                    _ => {
                        return Err(format!(
                            "this limit does not apply to element `{}`",
                            spec.name
                        ));
                    }
                }
            }
            _ => return Err("this kind of limit is not supported on that target yet".into()),
        }
        Ok(())
    }
}

fn clamp3(v: &LimitValue, what: &str) -> Result<Clamp3, String> {
    match v {
        LimitValue::Norm(n) => Ok(Clamp3::Norm(*n)),
        LimitValue::PerAxis(a) if a.len() == 3 => Ok(Clamp3::PerAxis([a[0], a[1], a[2]])),
        LimitValue::PerAxis(a) => Err(format!(
            "a per-axis {what} limit needs 3 values, got {}",
            a.len()
        )),
    }
}

fn torque_clamp(v: &LimitValue, n: usize) -> Result<TorqueClamp, String> {
    match v {
        LimitValue::Norm(m) => Ok(TorqueClamp::Norm(*m)),
        LimitValue::PerAxis(a) if a.len() == n => {
            Ok(TorqueClamp::PerAxis(a.iter().copied().collect()))
        }
        LimitValue::PerAxis(a) => Err(format!(
            "a per-joint torque limit needs {n} values, got {}",
            a.len()
        )),
    }
}

fn wrench_limit(s: &prog::Saturation) -> Result<Option<WrenchLimit>, String> {
    if s.force.is_none() && s.torque.is_none() {
        return Ok(None);
    }
    Ok(Some(WrenchLimit {
        force: s.force.as_ref().map(|v| clamp3(v, "force")).transpose()?,
        torque: s.torque.as_ref().map(|v| clamp3(v, "torque")).transpose()?,
    }))
}

fn damping_ref(m: DampingMode) -> DampingRef {
    match m {
        DampingMode::Ground => DampingRef::Ground,
        DampingMode::Reference => DampingRef::Reference,
    }
}

/// The named point of a scene object, in the robot base frame. A cloth's `corner(i)` counts
/// counter-clockwise seen from above from (+x, +y): 0 = (+x, +y), 1 = (−x, +y), 2 = (−x, −y),
/// 3 = (+x, −y); a table's or shoe's point 0 is the centre of its top.
pub fn object_point(kind: &ObjectKind, index: usize) -> Option<Vector3<f64>> {
    match kind {
        ObjectKind::Cloth { position, size, .. } => {
            let (w, d) = (size[0] / 2.0, size[1] / 2.0);
            let c = [(d, w), (-d, w), (-d, -w), (d, -w)];
            c.get(index)
                .map(|(dx, dy)| position + Vector3::new(*dx, *dy, 0.0))
        }
        ObjectKind::Table { position, size } if index == 0 => {
            Some(position + Vector3::new(0.0, 0.0, size.z / 2.0))
        }
        ObjectKind::Shoe {
            position, height, ..
        } if index == 0 => Some(position + Vector3::new(0.0, 0.0, *height)),
        _ => None,
    }
}

impl Schedule {
    /// Lowers a checked program onto a robot model. Every problem is reported with the span of
    /// the script text that caused it.
    pub fn compile(
        program: &Program,
        model: &Model,
        source: Arc<SourceFile>,
    ) -> Result<Schedule, Vec<Diagnostic>> {
        let mut diags = Vec::new();
        let src = &source;
        // Arms: one model chain each; the tip is the first alternative the model has.
        let mut arms = Vec::new();
        for (i, arm) in program.robot.arms.iter().enumerate() {
            let tip = std::iter::once(arm.tip.node.clone())
                .chain(arm.tip_alternatives.iter().cloned())
                .find(|t| model.frame_id(t).is_some());
            let Some(tip) = tip else {
                diags.push(
                    err(
                        "imp::unknown-frame",
                        arm.tip.span,
                        format!(
                            "arm `{}`: the robot has none of the tip frames written",
                            arm.name.node
                        ),
                        src,
                    )
                    .with_help(format!("frames tried: {}", arm.tip_alternatives.join(", "))),
                );
                continue;
            };
            match model.chain(&arm.base.node, &tip) {
                Ok(chain) => arms.push(ArmPlan {
                    name: arm.name.node.clone(),
                    span: arm.span,
                    tip,
                    chain,
                    control_chain: i,
                    tip_slot: i,
                }),
                Err(mut d) => {
                    d.labels.push(crate::diagnostics::Label {
                        span: arm.span,
                        message: String::new(),
                    });
                    d.source = Some(src.clone());
                    diags.push(d);
                }
            }
        }
        if !diags.is_empty() {
            return Err(diags);
        }
        let mut chains: Vec<ChainSpec> = arms
            .iter()
            .map(|a| crate::control::chain_spec(&a.name, &a.chain))
            .collect();
        let mut model_chains: Vec<Chain> = arms.iter().map(|a| a.chain.clone()).collect();
        let mut frames: Vec<FrameSpec> = arms
            .iter()
            .map(|a| FrameSpec {
                name: a.tip.clone(),
                chain: a.control_chain,
                limit: None,
            })
            .collect();
        let mut frame_chains: Vec<Chain> = model_chains.clone();
        // A frame slot for a named frame on an arm: its own chain from the arm's base.
        let mut frame_slot =
            |fr: &prog::FrameRef, span: Span, diags: &mut Vec<Diagnostic>| -> Option<usize> {
                let arm = arms.get(fr.arm.0)?;
                let Some(name) = &fr.frame else {
                    return Some(arm.tip_slot);
                };
                if let Some(i) = frames.iter().position(|f| &f.name == name) {
                    return Some(i);
                }
                let base = model.frame(arm.chain.base()).name.clone();
                match model.chain(&base, name) {
                    Ok(ch) => {
                        chains.push(crate::control::chain_spec(name, &ch));
                        model_chains.push(ch.clone());
                        frame_chains.push(ch);
                        frames.push(FrameSpec {
                            name: name.clone(),
                            chain: chains.len() - 1,
                            limit: None,
                        });
                        Some(frames.len() - 1)
                    }
                    Err(mut d) => {
                        d.labels.push(crate::diagnostics::Label {
                            span,
                            message: String::new(),
                        });
                        d.source = Some(src.clone());
                        diags.push(d);
                        None
                    }
                }
            };

        let mut specs = Vec::new();
        let mut plans = Vec::new();
        for el in program.elements.iter() {
            let span = el.span;
            let bad = |msg: String| err("imp::compile-element", span, msg, src);
            let n_of = |a: ArmId| arms.get(a.0).map_or(0, |p| p.chain.num_dofs());
            // Walls and fields are one unilateral element with a plane or a sphere.
            let field = |arm: ArmId, shape: FieldShape, stiffness: f64, damping: f64| {
                el.saturation
                    .force
                    .as_ref()
                    .map(|v| clamp3(v, "force"))
                    .transpose()
                    .map_err(bad)
                    .map(|limit| {
                        (
                            CKind::Field {
                                frame: arms[arm.0].tip_slot,
                                element: UnilateralField { limit },
                            },
                            ElementParams::Field(FieldParams {
                                shape,
                                stiffness,
                                damping,
                            }),
                            RefPlan::None,
                            Some(arm.0),
                        )
                    })
            };
            let lowered: Result<(CKind, ElementParams, RefPlan, Option<usize>), Diagnostic> = match &el.kind {
                prog::ElementKind::Cartesian(c) => wrench_limit(&el.saturation).map_err(bad).map(|limit| {
                    (
                        CKind::Cartesian {
                            frame: arms[c.arm.0].tip_slot,
                            element: CartesianSpringDamper { damping: damping_ref(c.damping_mode), limit },
                        },
                        ElementParams::Cartesian(CartesianParams {
                            stiffness: c.stiffness,
                            damping: c.damping,
                            reference: Isometry3::identity(),
                            reference_twist: Vector6::zeros(),
                        }),
                        RefPlan::Pose(c.reference.clone()),
                        Some(c.arm.0),
                    )
                }),
                prog::ElementKind::Joint(j) => {
                    let n = n_of(j.arm);
                    el.saturation
                        .torque
                        .as_ref()
                        .map(|v| torque_clamp(v, n))
                        .transpose()
                        .map_err(bad)
                        .map(|limit| {
                            (
                                CKind::Joint {
                                    chain: arms[j.arm.0].control_chain,
                                    element: JointSpringDamper { damping: damping_ref(j.damping_mode), limit },
                                },
                                ElementParams::Joint(JointParams {
                                    stiffness: j.stiffness.clone(),
                                    damping: j.damping.clone(),
                                    reference: DVector::zeros(n),
                                    reference_velocity: DVector::zeros(n),
                                }),
                                RefPlan::Joint(j.reference.clone()),
                                Some(j.arm.0),
                            )
                        })
                }
                prog::ElementKind::Spring(s) => {
                    let fa = frame_slot(&s.a, span, &mut diags);
                    let fb = frame_slot(&s.b, span, &mut diags);
                    match (fa, fb) {
                        (Some(frame_a), Some(frame_b)) => el
                            .saturation
                            .force
                            .as_ref()
                            .map(|v| clamp3(v, "force"))
                            .transpose()
                            .map_err(bad)
                            .map(|limit| {
                                (
                                    CKind::TwoFrame { frame_a, frame_b, element: TwoFrameSpring { limit } },
                                    ElementParams::TwoFrame(TwoFrameParams {
                                        stiffness: s.stiffness,
                                        damping: s.damping,
                                        rest_length: s.rest_length,
                                    }),
                                    RefPlan::None,
                                    Some(s.a.arm.0),
                                )
                            }),
                        _ => Err(bad(format!("element `{}` names a frame the robot does not have", el.name.node))),
                    }
                }
                prog::ElementKind::Wall(w) => field(
                    w.arm,
                    FieldShape::Plane { point: Point3::from(w.point), normal: w.normal },
                    w.stiffness,
                    w.damping,
                ),
                prog::ElementKind::Field(f) => field(
                    f.arm,
                    FieldShape::Sphere { center: Point3::from(f.center), radius: f.radius },
                    f.stiffness,
                    f.damping,
                ),
                prog::ElementKind::Nullspace(ns) => {
                    let n = n_of(ns.arm);
                    let limit = match el.saturation.torque.as_ref().map(|v| torque_clamp(v, n)).transpose() {
                        Ok(l) => l,
                        Err(m) => {
                            diags.push(bad(m));
                            None
                        }
                    };
                    let frame = arms[ns.arm.0].tip_slot;
                    match &ns.method {
                        prog::NullspaceMethod::Projected { weight, pinv_threshold } => {
                            let threshold = if *pinv_threshold > 0.0 { PinvThreshold::Absolute(*pinv_threshold) } else { PinvThreshold::MatlabDefault };
                            let w = (weight.nrows() > 0).then_some(weight);
                            NullspaceProjection::new(n, TaskAxes([true; 6]), w, threshold, DampingRef::Ground, limit)
                                .map_err(|e| bad(e.to_string()))
                                .map(|element| {
                                    (
                                        CKind::NullspaceProjection { frame, element },
                                        ElementParams::NullspaceProjection(JointParams {
                                            stiffness: ns.stiffness.clone(),
                                            damping: ns.damping.clone(),
                                            reference: DVector::zeros(n),
                                            reference_velocity: DVector::zeros(n),
                                        }),
                                        RefPlan::Joint(ns.reference.clone()),
                                        Some(ns.arm.0),
                                    )
                                })
                        }
                        prog::NullspaceMethod::ImpedanceBased { eigen_threshold, ramp } => {
                            if *ramp > 0.0 {
                                Err(bad("a time ramp on the impedance-based nullspace is not supported by the runtime yet; leave `ramp` out".into()))
                            } else {
                                let k = ns.stiffness.diagonal().mean();
                                let b = ns.damping.diagonal().mean();
                                ImpedanceNullspace::new(n, TaskAxes([true; 6]), limit).map_err(|e| bad(e.to_string())).map(|element| {
                                    (
                                        CKind::ImpedanceNullspace { frame, element },
                                        ElementParams::ImpedanceNullspace(ImpedanceNullspaceParams {
                                            task_stiffness: Matrix6::zeros(),
                                            null_stiffness: k,
                                            null_damping: b,
                                            singular: (*eigen_threshold > 0.0).then_some(SingularFill { threshold: *eigen_threshold, stiffness: k, ramp_full: None }),
                                            reference: DVector::zeros(n),
                                        }),
                                        RefPlan::Joint(ns.reference.clone()),
                                        Some(ns.arm.0),
                                    )
                                })
                            }
                        }
                    }
                }
                prog::ElementKind::InertiaShaping(_) => Err(bad(
                    "inertia shaping compiles in the element library but the runtime does not feed it measured forces yet".into(),
                )),
            };
            match lowered {
                Ok((kind, initial, reference, arm)) => {
                    specs.push(ElementSpec {
                        name: el.name.node.clone(),
                        kind,
                    });
                    plans.push(ElementPlan {
                        name: el.name.node.clone(),
                        span,
                        arm,
                        initial,
                        reference,
                        initially_active: false,
                        task_stiffness_from: None,
                    });
                }
                Err(d) => diags.push(d),
            }
        }
        if !diags.is_empty() {
            return Err(diags);
        }
        // An impedance-based nullspace reflects the stiffness of the first Cartesian element on its arm.
        for i in 0..plans.len() {
            if matches!(plans[i].initial, ElementParams::ImpedanceNullspace(_)) {
                let arm = plans[i].arm;
                let from = plans
                    .iter()
                    .position(|p| p.arm == arm && matches!(p.initial, ElementParams::Cartesian(_)));
                if from.is_none() {
                    diags.push(err("imp::compile-element", plans[i].span, format!("impedance-based nullspace `{}` needs a Cartesian element on the same arm", plans[i].name), src));
                }
                plans[i].task_stiffness_from = from;
            }
        }
        // Task-wide limits on top of the URDF effort limits; a limit in a phase holds from that
        // phase on, each phase with limits getting its own controller (same layout, so the
        // tick's data fits them all).
        let num_dof = model.num_dofs();
        let effort = model.effort_limits();
        let dt = 1.0 / program.robot.rate_hz;
        let mut limits = LimitSet {
            frames,
            specs,
            joint_limits: effort.clone(),
            rate_limit: None,
        };
        for lim in &program.task.limits {
            if let Err(m) = limits.apply(&lim.node, &arms, &chains, &effort, dt) {
                diags.push(err("imp::compile-limit", lim.span, m, src));
            }
        }
        let mut phase_limits: Vec<Option<LimitSet>> = Vec::new();
        let mut current = limits.clone();
        for ph in &program.task.phases {
            let mut changed = false;
            for a in &ph.actions {
                if let Action::Limit(l) = &a.node {
                    changed = true;
                    if let Err(m) = current.apply(l, &arms, &chains, &effort, dt) {
                        diags.push(err("imp::compile-limit", a.span, m, src));
                    }
                }
            }
            phase_limits.push(changed.then(|| current.clone()));
        }
        if !diags.is_empty() {
            return Err(diags);
        }
        let build = |spec: ControllerSpec| {
            Controller::new(spec).map_err(|e| vec![e.to_diagnostic().with_source(src.clone())])
        };
        let spec = limits.into_spec(num_dof, chains);
        let mut controllers = vec![build(spec.clone())?];
        let mut phase_controller = Vec::with_capacity(phase_limits.len());
        for set in phase_limits {
            if let Some(set) = set {
                controllers.push(build(set.into_spec(num_dof, spec.chains.clone()))?);
            }
            phase_controller.push(controllers.len() - 1);
        }
        let binding = RobotBinding::new(model, &spec, model_chains, frame_chains)
            .map_err(|e| vec![e.to_diagnostic().with_source(src.clone())])?;
        let ref_order = reference_order(program, &plans, src)?;
        let max_waypoints = program
            .task
            .phases
            .iter()
            .flat_map(|p| p.actions.iter())
            .map(|a| match &a.node {
                Action::Move { motion, .. } => match &motion.target {
                    MoveTarget::Through(pts) => pts.len(),
                    _ => 1,
                },
                _ => 0,
            })
            .max()
            .unwrap_or(0)
            .max(1);
        Ok(Schedule {
            source: source.clone(),
            task_name: program.task.name.node.clone(),
            rate_hz: program.robot.rate_hz,
            arms,
            controllers,
            phase_controller,
            binding,
            elements: plans,
            phases: program
                .task
                .phases
                .iter()
                .map(|p| PhasePlan {
                    name: p.name.node.clone(),
                    span: p.span,
                    duration: p.duration,
                    until: p.until.clone(),
                    timeout: p.timeout,
                    actions: p.actions.clone(),
                })
                .collect(),
            probes: program.probes.clone(),
            objects: program.objects.clone(),
            ref_order,
            max_waypoints,
        })
    }

    /// The line and text of a span of the script, for fault messages (`shoeshine.imp:42`).
    pub fn locate(&self, span: Span) -> String {
        let (line, _) = crate::span::line_col(&self.source.text, span.start as usize);
        format!("{}:{line}", self.source.name)
    }
}

/// Followed references first; a cycle of elements following each other is an error.
fn reference_order(
    program: &Program,
    plans: &[ElementPlan],
    src: &Arc<SourceFile>,
) -> Result<Vec<usize>, Vec<Diagnostic>> {
    let follows = |i: usize| -> Option<usize> {
        match &plans[i].reference {
            RefPlan::Pose(PoseRef {
                base: RefBase::Element(ElementId(e)),
                ..
            }) => Some(*e),
            _ => None,
        }
    };
    let mut order = Vec::with_capacity(plans.len());
    let mut state = vec![0u8; plans.len()];
    fn visit(
        i: usize,
        follows: &dyn Fn(usize) -> Option<usize>,
        state: &mut [u8],
        order: &mut Vec<usize>,
    ) -> Result<(), usize> {
        match state[i] {
            2 => return Ok(()),
            1 => return Err(i),
            _ => {}
        }
        state[i] = 1;
        if let Some(j) = follows(i)
            && j < state.len()
        {
            visit(j, follows, state, order)?;
        }
        state[i] = 2;
        order.push(i);
        Ok(())
    }
    for i in 0..plans.len() {
        if let Err(c) = visit(i, &follows, &mut state, &mut order) {
            let span = program.elements.get(c).map_or(Span::default(), |e| e.span);
            return Err(vec![err(
                "imp::reference-cycle",
                span,
                format!(
                    "the reference of `{}` follows itself through other elements",
                    plans[c].name
                ),
                src,
            )]);
        }
    }
    Ok(order)
}

// ---------------------------------------------------------------------------------------------
// Per-tick state of a schedule

/// A Cartesian reference as it evolves: a move (segment queue) plus oscillations, or following another element.
#[derive(Clone, Debug)]
struct PoseTrack {
    /// The element whose reference this one follows; its segment then moves the offset.
    follow: Option<usize>,
    segment: Segment,
    segment_start: f64,
    /// Remaining waypoints of a `through` move, with the duration of each leg.
    waypoints: Vec<(Vector3<f64>, f64)>,
    profile: TrajProfile,
    oscillations: Vec<(OscSpec, f64)>,
    state: RefState,
}

/// A joint reference as it evolves.
#[derive(Clone, Debug)]
struct JointTrack {
    from: DVector<f64>,
    to: DVector<f64>,
    start: f64,
    duration: f64,
    profile: TrajProfile,
}

/// A gain change in progress.
#[derive(Clone, Debug)]
struct GainRamp {
    from_k: DMatrix<f64>,
    from_b: DMatrix<f64>,
    to_k: DMatrix<f64>,
    to_b: DMatrix<f64>,
    start: f64,
    duration: f64,
    running: bool,
}

/// What the schedule wants the runtime to do this tick, besides the torques.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    Grip {
        arm: usize,
        close: bool,
    },
    Push {
        arm: usize,
        force: Vector3<f64>,
        duration: f64,
    },
    Release {
        object: usize,
        arm: usize,
    },
    RemoveObject {
        object: usize,
    },
    /// A scene object that joins the scene at the start of a phase (a bar bolted from then on).
    Attach {
        object: usize,
    },
}

/// Per-tick schedule state, allocated once by [`Schedule::make_data`].
#[derive(Clone, Debug)]
pub struct ScheduleData {
    /// Time of the last advance, s.
    pub now: f64,
    pub phase: usize,
    pub phase_start: f64,
    pub finished: bool,
    /// The current phase ended by its timeout rather than its condition.
    pub timed_out: Vec<bool>,
    pub active: Vec<bool>,
    poses: Vec<Option<PoseTrack>>,
    joints: Vec<Option<JointTrack>>,
    gains: Vec<GainRamp>,
    /// Timed events of the current phase: (time after phase start, event, fired).
    pending: Vec<(f64, Event, bool)>,
    /// Events that became due this tick.
    pub due: Vec<Event>,
    settle_since: Vec<Option<f64>>,
}

/// What the conditions of a phase can read each tick.
pub struct Signals<'a> {
    pub probes: &'a [f64],
}

fn lerp_into(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, s: f64) {
    for ((o, x), y) in out.iter_mut().zip(a.iter()).zip(b.iter()) {
        *o = x + (y - x) * s;
    }
}

fn gains_of(p: &ElementParams) -> (DMatrix<f64>, DMatrix<f64>) {
    match p {
        ElementParams::Cartesian(c) => (
            DMatrix::from_iterator(6, 6, c.stiffness.iter().copied()),
            DMatrix::from_iterator(6, 6, c.damping.iter().copied()),
        ),
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            (j.stiffness.clone(), j.damping.clone())
        }
        ElementParams::TwoFrame(t) => (
            DMatrix::from_element(1, 1, t.stiffness),
            DMatrix::from_element(1, 1, t.damping),
        ),
        ElementParams::Field(f) => (
            DMatrix::from_element(1, 1, f.stiffness),
            DMatrix::from_element(1, 1, f.damping),
        ),
        ElementParams::ImpedanceNullspace(n) => (
            DMatrix::from_element(1, 1, n.null_stiffness),
            DMatrix::from_element(1, 1, n.null_damping),
        ),
        ElementParams::InertiaShaping(i) => (
            DMatrix::from_iterator(6, 6, i.impedance.stiffness.iter().copied()),
            DMatrix::from_iterator(6, 6, i.impedance.damping.iter().copied()),
        ),
    }
}

/// Copies an element's current gains into preallocated matrices of the shape [`gains_of`] gives.
fn read_gains_into(p: &ElementParams, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
    match p {
        ElementParams::Cartesian(c) => {
            k.iter_mut()
                .zip(c.stiffness.iter())
                .for_each(|(o, v)| *o = *v);
            b.iter_mut()
                .zip(c.damping.iter())
                .for_each(|(o, v)| *o = *v);
        }
        ElementParams::InertiaShaping(i) => {
            k.iter_mut()
                .zip(i.impedance.stiffness.iter())
                .for_each(|(o, v)| *o = *v);
            b.iter_mut()
                .zip(i.impedance.damping.iter())
                .for_each(|(o, v)| *o = *v);
        }
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            k.copy_from(&j.stiffness);
            b.copy_from(&j.damping);
        }
        ElementParams::TwoFrame(t) => (k[(0, 0)], b[(0, 0)]) = (t.stiffness, t.damping),
        ElementParams::Field(f) => (k[(0, 0)], b[(0, 0)]) = (f.stiffness, f.damping),
        ElementParams::ImpedanceNullspace(n) => {
            (k[(0, 0)], b[(0, 0)]) = (n.null_stiffness, n.null_damping)
        }
    }
}

fn iso(position: &Vector3<f64>, orientation: &UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(*position), *orientation)
}

impl Schedule {
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The controller that runs in `phase` (past the last phase, the last phase's).
    pub fn controller(&self, phase: usize) -> &Controller {
        let i = self
            .phase_controller
            .get(phase)
            .or(self.phase_controller.last())
            .copied()
            .unwrap_or(0);
        &self.controllers[i]
    }

    /// Fresh schedule state and controller data, sized once.
    pub fn make_data(&self) -> Result<(ScheduleData, ControlData), Diagnostic> {
        let params: Vec<ElementParams> = self.elements.iter().map(|e| e.initial.clone()).collect();
        let cdata = self.controllers[0]
            .make_data(params)
            .map_err(|e| e.to_diagnostic().with_source(self.source.clone()))?;
        let n = self.elements.len();
        let max_pending = self
            .phases
            .iter()
            .map(|p| p.actions.len())
            .max()
            .unwrap_or(0);
        let max_osc = self
            .phases
            .iter()
            .map(|p| {
                p.actions
                    .iter()
                    .filter(|a| matches!(a.node, Action::Oscillate { .. }))
                    .count()
            })
            .max()
            .unwrap_or(0);
        let rest = RefState::at_rest(Vector3::zeros(), UnitQuaternion::identity());
        let poses = self
            .elements
            .iter()
            .map(|e| {
                matches!(e.reference, RefPlan::Pose(_)).then(|| PoseTrack {
                    follow: None,
                    segment: Segment {
                        from_position: Vector3::zeros(),
                        from_orientation: UnitQuaternion::identity(),
                        to_position: Vector3::zeros(),
                        to_orientation: UnitQuaternion::identity(),
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                    },
                    segment_start: 0.0,
                    waypoints: Vec::with_capacity(self.max_waypoints),
                    profile: TrajProfile::Linear,
                    oscillations: Vec::with_capacity(max_osc.max(1)),
                    state: rest,
                })
            })
            .collect();
        let joints = self
            .elements
            .iter()
            .map(|e| {
                matches!(e.reference, RefPlan::Joint(_)).then(|| {
                    let n = e.arm.map_or(0, |a| self.arms[a].chain.num_dofs());
                    JointTrack {
                        from: DVector::zeros(n),
                        to: DVector::zeros(n),
                        start: 0.0,
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                    }
                })
            })
            .collect();
        let gains = self
            .elements
            .iter()
            .map(|e| {
                let (k, b) = gains_of(&e.initial);
                GainRamp {
                    from_k: k.clone(),
                    from_b: b.clone(),
                    to_k: k,
                    to_b: b,
                    start: 0.0,
                    duration: 0.0,
                    running: false,
                }
            })
            .collect();
        Ok((
            ScheduleData {
                now: 0.0,
                phase: 0,
                phase_start: 0.0,
                finished: self.phases.is_empty(),
                timed_out: vec![false; self.phases.len()],
                active: vec![false; n],
                poses,
                joints,
                gains,
                pending: Vec::with_capacity(max_pending),
                due: Vec::with_capacity(max_pending),
                settle_since: vec![None; n],
            },
            cdata,
        ))
    }

    /// Direction and centre of element `e`'s first running oscillation, if it has one.
    pub fn oscillation_of(
        &self,
        sd: &ScheduleData,
        e: usize,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let track = sd.poses.get(e)?.as_ref()?;
        let (osc, t0) = track.oscillations.first()?;
        let (offset, _) = osc.eval(sd.now - t0);
        Some((osc.direction, track.state.position - offset))
    }

    /// The current reference of Cartesian element `e` (its tip pose before it was switched on).
    pub fn reference_of(&self, sd: &ScheduleData, e: usize) -> Option<RefState> {
        sd.poses.get(e)?.as_ref().map(|p| p.state)
    }

    fn tip_pose(&self, cdata: &ControlData, e: usize) -> Option<Isometry3<f64>> {
        let arm = self.elements[e].arm?;
        Some(cdata.frames[self.arms[arm].tip_slot].pose)
    }

    fn resolve_pose(
        &self,
        sd: &ScheduleData,
        cdata: &ControlData,
        e: usize,
        pr: &PoseRef,
    ) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let tip = self.tip_pose(cdata, e).unwrap_or_else(Isometry3::identity);
        let (p, o) = match &pr.base {
            RefBase::Fixed(pose) => (pose.position, pose.orientation),
            RefBase::Start => (tip.translation.vector, tip.rotation),
            RefBase::Element(ElementId(f)) => match self.reference_of(sd, *f) {
                Some(r) => (r.position, r.orientation),
                None => (tip.translation.vector, tip.rotation),
            },
            RefBase::ObjectPoint { object, index } => {
                let p = self
                    .objects
                    .get(object.0)
                    .and_then(|o| object_point(&o.kind, *index))
                    .unwrap_or(tip.translation.vector);
                (p, tip.rotation)
            }
        };
        (p + pr.offset, o)
    }

    /// Switches element `e` on at time `t`, taking its reference from the current state.
    fn activate(&self, sd: &mut ScheduleData, cdata: &ControlData, e: usize, t: f64) {
        sd.active[e] = true;
        match &self.elements[e].reference {
            RefPlan::Pose(pr) => {
                let (p, o) = self.resolve_pose(sd, cdata, e, pr);
                let follow = match pr.base {
                    RefBase::Element(ElementId(f)) => Some(f),
                    _ => None,
                };
                // A following reference keeps its offset in the segment.
                let seg_p = if follow.is_some() { pr.offset } else { p };
                if let Some(track) = sd.poses[e].as_mut() {
                    track.follow = follow;
                    track.segment = Segment {
                        from_position: seg_p,
                        from_orientation: o,
                        to_position: seg_p,
                        to_orientation: o,
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                    };
                    track.segment_start = t;
                    track.waypoints.clear();
                    track.oscillations.clear();
                    track.state = RefState::at_rest(p, o);
                }
            }
            RefPlan::Joint(jr) => {
                let arm = self.elements[e].arm.unwrap_or(0);
                if let Some(track) = sd.joints[e].as_mut() {
                    match jr {
                        JointRef::Fixed(q0) if q0.len() == track.to.len() => track.to.copy_from(q0),
                        _ => self.arms[arm]
                            .chain
                            .gather(cdata.q.as_slice(), track.to.as_mut_slice()),
                    }
                    track.from.copy_from(&track.to);
                    track.duration = 0.0;
                }
            }
            RefPlan::None => {}
        }
    }

    /// Starts phase `k` at time `t`: runs its actions and queues its timed events.
    fn start_phase(&self, sd: &mut ScheduleData, cdata: &mut ControlData, k: usize, t: f64) {
        sd.phase = k;
        sd.phase_start = t;
        sd.pending.clear();
        sd.settle_since.iter_mut().for_each(|s| *s = None);
        // Oscillations belong to the phase that started them.
        for track in sd.poses.iter_mut().flatten() {
            track.oscillations.clear();
        }
        let Some(phase) = self.phases.get(k) else {
            sd.finished = true;
            return;
        };
        for (i, o) in self.objects.iter().enumerate() {
            if let ObjectKind::Bar {
                attach_phase: Some(p),
                ..
            } = o.kind
                && p == k
                && k > 0
            {
                sd.pending.push((0.0, Event::Attach { object: i }, false));
            }
        }
        for a in &phase.actions {
            match &a.node {
                Action::Add(ElementId(e)) => self.activate(sd, cdata, *e, t),
                Action::Remove(ElementId(e)) => sd.active[*e] = false,
                Action::Retune {
                    element: ElementId(e),
                    gains,
                    over,
                } => {
                    let g = &mut sd.gains[*e];
                    read_gains_into(&cdata.params[*e], &mut g.from_k, &mut g.from_b);
                    if let Some(k) = &gains.stiffness
                        && k.shape() == g.to_k.shape()
                    {
                        g.to_k.copy_from(k);
                    } else {
                        g.to_k.copy_from(&g.from_k);
                    }
                    if let Some(b) = &gains.damping
                        && b.shape() == g.to_b.shape()
                    {
                        g.to_b.copy_from(b);
                    } else {
                        g.to_b.copy_from(&g.from_b);
                    }
                    g.start = t;
                    g.duration = over.unwrap_or(0.0);
                    g.running = true;
                }
                Action::Move {
                    element: ElementId(e),
                    motion,
                } => self.start_move(sd, cdata, *e, motion, t),
                Action::Oscillate {
                    element: ElementId(e),
                    oscillation,
                } => {
                    if let Some(track) = sd.poses[*e].as_mut() {
                        track.oscillations.push((
                            OscSpec {
                                amplitude: oscillation.amplitude,
                                frequency_hz: oscillation.frequency,
                                phase_rad: oscillation.phase_offset,
                                direction: oscillation.direction,
                                ramp: oscillation.ramp,
                            },
                            t,
                        ));
                    }
                }
                Action::Grip { arm, close, after } => sd.pending.push((
                    *after,
                    Event::Grip {
                        arm: arm.0,
                        close: *close,
                    },
                    false,
                )),
                Action::Push {
                    arm,
                    force,
                    duration,
                    after,
                } => sd.pending.push((
                    *after,
                    Event::Push {
                        arm: arm.0,
                        force: *force,
                        duration: *duration,
                    },
                    false,
                )),
                Action::Release { object, arm, after } => sd.pending.push((
                    *after,
                    Event::Release {
                        object: object.0,
                        arm: arm.0,
                    },
                    false,
                )),
                Action::RemoveObject { object, after } => {
                    sd.pending
                        .push((*after, Event::RemoveObject { object: object.0 }, false))
                }
                Action::Limit(_) => {}
            }
        }
    }

    fn start_move(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        e: usize,
        motion: &prog::Motion,
        t: f64,
    ) {
        let profile = match motion.profile {
            prog::Profile::Linear => TrajProfile::Linear,
            prog::Profile::MinJerk => TrajProfile::MinJerk,
        };
        let dt = self.dt();
        if let MoveTarget::Joints(q) = &motion.target {
            if let Some(track) = sd.joints[e].as_mut()
                && q.len() == track.to.len()
            {
                // The move starts where the reference is now.
                let s_now = if track.duration > 0.0 {
                    track.profile.eval((t - track.start) / track.duration).0
                } else {
                    1.0
                };
                for i in 0..track.from.len() {
                    track.from[i] += (track.to[i] - track.from[i]) * s_now;
                }
                track.to.copy_from(q);
                track.start = t;
                track.profile = profile;
                let dist = (&track.to - &track.from).amax();
                track.duration = match motion.timing {
                    Timing::Over(d) => d,
                    Timing::Speed(v) if v > 0.0 => (dist / v).max(dt),
                    _ => 0.0,
                };
            }
            return;
        }
        let target = match &motion.target {
            MoveTarget::To(pr) => Some(self.resolve_pose(sd, cdata, e, pr)),
            _ => None,
        };
        let Some(track) = sd.poses[e].as_mut() else {
            return;
        };
        // A relative move of a following reference moves its offset; any other move takes over
        // from following.
        if let (Some(_), MoveTarget::By(d)) = (track.follow, &motion.target) {
            let off = track.segment.eval(t - track.segment_start);
            let duration = match motion.timing {
                Timing::Over(d) => d,
                Timing::Speed(v) => {
                    Segment::duration_at_speed(&off.position, &(off.position + d), v, dt)
                }
                Timing::Instant => 0.0,
            };
            track.segment = Segment {
                from_position: off.position,
                from_orientation: off.orientation,
                to_position: off.position + d,
                to_orientation: off.orientation,
                duration,
                profile,
            };
            track.segment_start = t;
            return;
        }
        track.follow = None;
        let now = track.state;
        let (to_p, to_o, rest): (Vector3<f64>, UnitQuaternion<f64>, &[Vector3<f64>]) =
            match (&motion.target, target) {
                (MoveTarget::To(_), Some((p, o))) => (p, o, &[]),
                (MoveTarget::By(d), _) => (now.position + d, now.orientation, &[]),
                (MoveTarget::Position(p), _) => (*p, now.orientation, &[]),
                (MoveTarget::Through(pts), _) if !pts.is_empty() => {
                    (pts[0], now.orientation, &pts[1..])
                }
                _ => (now.position, now.orientation, &[]),
            };
        let leg = |from: &Vector3<f64>, to: &Vector3<f64>| match motion.timing {
            Timing::Over(d) => d,
            Timing::Speed(v) => Segment::duration_at_speed(from, to, v, dt),
            Timing::Instant => 0.0,
        };
        let n_legs = 1 + rest.len();
        let first = match (motion.timing, &motion.target) {
            (Timing::Over(d), MoveTarget::Through(_)) => d / n_legs as f64,
            _ => leg(&now.position, &to_p),
        };
        track.segment = Segment {
            from_position: now.position,
            from_orientation: now.orientation,
            to_position: to_p,
            to_orientation: to_o,
            duration: first,
            profile,
        };
        track.segment_start = t;
        track.profile = profile;
        track.waypoints.clear();
        let mut prev = to_p;
        for p in rest {
            let d = match motion.timing {
                Timing::Over(d) => d / n_legs as f64,
                _ => leg(&prev, p),
            };
            if track.waypoints.len() < track.waypoints.capacity() {
                track.waypoints.push((*p, d));
            }
            prev = *p;
        }
        // Waypoints are consumed from the back.
        track.waypoints.reverse();
    }

    /// Starts the task at time `t`: switches on the elements that are never added and runs phase 0.
    /// Call after the runtime has filled `cdata.q` and the frames once.
    pub fn calc_start(&self, sd: &mut ScheduleData, cdata: &mut ControlData, t: f64) {
        sd.now = t;
        for e in self.ref_order.iter().copied() {
            if self.elements[e].initially_active {
                self.activate(sd, cdata, e, t);
            }
        }
        self.start_phase(sd, cdata, 0, t);
        self.calc_references(sd, cdata, t);
    }

    /// Advances the schedule to time `t`: phase transitions, gain ramps, references and timed
    /// events (left in `sd.due`). Returns the index of a phase that just started, if any.
    /// Allocates nothing.
    pub fn calc_advance(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<usize> {
        sd.due.clear();
        sd.now = t;
        if sd.finished {
            return None;
        }
        let mut started = None;
        if let Some(reason) = self.phase_done(sd, cdata, signals, t) {
            if reason {
                sd.timed_out[sd.phase] = true;
            }
            let next = sd.phase + 1;
            self.start_phase(sd, cdata, next, t);
            if sd.finished {
                return None;
            }
            started = Some(next);
        }
        let tp = t - sd.phase_start;
        for (after, ev, fired) in sd.pending.iter_mut() {
            if !*fired && tp + 1e-12 >= *after {
                *fired = true;
                sd.due.push(*ev);
            }
        }
        self.calc_references(sd, cdata, t);
        started
    }

    /// `Some(timed_out)` when the current phase is over at time `t`.
    fn phase_done(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<bool> {
        let phase = &self.phases[sd.phase];
        let tp = t - sd.phase_start;
        let eps = 1e-9;
        if let Some(d) = phase.duration
            && tp + eps >= d
        {
            return Some(false);
        }
        if let Some(c) = &phase.until
            && self.condition_holds(sd, cdata, signals, &c.node, tp, t)
        {
            return Some(false);
        }
        if let Some(to) = phase.timeout
            && tp + eps >= to
        {
            return Some(true);
        }
        None
    }

    fn condition_holds(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        c: &Condition,
        tp: f64,
        t: f64,
    ) -> bool {
        match c {
            Condition::Any(cs) => cs
                .iter()
                .any(|c| self.condition_holds(sd, cdata, signals, &c.node, tp, t)),
            Condition::Time(d) => tp + 1e-9 >= *d,
            Condition::Probe {
                probe,
                above,
                threshold,
            } => {
                let v = signals.probes.get(probe.0).copied().unwrap_or(f64::NAN);
                v.is_finite()
                    && if *above {
                        v > *threshold
                    } else {
                        v < *threshold
                    }
            }
            Condition::Distance { element, within } => self
                .distance(sd, cdata, element.0)
                .is_some_and(|d| d <= *within),
            Condition::Settled {
                element,
                within,
                speed,
            } => {
                let e = element.0;
                let close = self.distance(sd, cdata, e).is_some_and(|d| d <= *within);
                let slow = self.elements[e].arm.is_some_and(|a| {
                    let slot = self.arms[a].tip_slot;
                    let j = &cdata.frames[slot].jacobian;
                    let ch = &self.arms[a].chain;
                    let mut v = Vector3::<f64>::zeros();
                    for (c, &dof) in ch.dofs().iter().enumerate().take(j.ncols()) {
                        for r in 0..3 {
                            v[r] += j[(r, c)] * cdata.qdot[dof];
                        }
                    }
                    v.norm() <= *speed
                });
                if close && slow {
                    // Settled means it has stayed so for a tenth of a second.
                    let since = *sd.settle_since[e].get_or_insert(t);
                    t - since >= 0.1
                } else {
                    sd.settle_since[e] = None;
                    false
                }
            }
        }
    }

    /// Distance from element `e`'s tip to its reference, m.
    pub fn distance(&self, sd: &ScheduleData, cdata: &ControlData, e: usize) -> Option<f64> {
        let r = self.reference_of(sd, e)?;
        let tip = self.tip_pose(cdata, e)?;
        Some((tip.translation.vector - r.position).norm())
    }

    /// Evaluates every reference and gain ramp at time `t` into the controller parameters.
    fn calc_references(&self, sd: &mut ScheduleData, cdata: &mut ControlData, t: f64) {
        for e in self.ref_order.iter().copied() {
            // Gains.
            let g = &mut sd.gains[e];
            if g.running {
                let s = if g.duration > 0.0 {
                    ((t - g.start) / g.duration).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                write_interpolated(
                    &mut cdata.params[e],
                    &g.from_k,
                    &g.from_b,
                    &g.to_k,
                    &g.to_b,
                    s,
                );
                if s >= 1.0 {
                    g.running = false;
                }
            }
            // Cartesian references.
            let leader = sd.poses[e]
                .as_ref()
                .and_then(|tr| tr.follow)
                .and_then(|f| self.reference_of(sd, f));
            if let Some(track) = sd.poses[e].as_mut() {
                let mut st = if let Some(r) = leader {
                    let off = track.segment.eval(t - track.segment_start);
                    RefState {
                        position: r.position + off.position,
                        linear_velocity: r.linear_velocity + off.linear_velocity,
                        ..r
                    }
                } else {
                    let mut local = t - track.segment_start;
                    while local >= track.segment.duration
                        && let Some((p, d)) = track.waypoints.pop()
                    {
                        let end = track.segment.eval(f64::INFINITY);
                        track.segment_start += track.segment.duration;
                        track.segment = Segment {
                            from_position: end.position,
                            from_orientation: end.orientation,
                            to_position: p,
                            to_orientation: end.orientation,
                            duration: d,
                            profile: track.profile,
                        };
                        local = t - track.segment_start;
                    }
                    track.segment.eval(local)
                };
                for (osc, t0) in &track.oscillations {
                    let (dp, dv) = osc.eval(t - t0);
                    st.position += dp;
                    st.linear_velocity += dv;
                }
                track.state = st;
                if let ElementParams::Cartesian(c) = &mut cdata.params[e] {
                    c.reference = iso(&st.position, &st.orientation);
                    c.reference_twist = Vector6::new(
                        st.linear_velocity.x,
                        st.linear_velocity.y,
                        st.linear_velocity.z,
                        st.angular_velocity.x,
                        st.angular_velocity.y,
                        st.angular_velocity.z,
                    );
                }
            }
            // Joint references.
            if let Some(track) = sd.joints[e].as_ref() {
                let (s, ds) = if track.duration > 0.0 {
                    track.profile.eval((t - track.start) / track.duration)
                } else {
                    (1.0, 0.0)
                };
                let rate = if track.duration > 0.0 && t - track.start < track.duration {
                    ds / track.duration
                } else {
                    0.0
                };
                let (reference, velocity) = match &mut cdata.params[e] {
                    ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
                        (&mut j.reference, Some(&mut j.reference_velocity))
                    }
                    ElementParams::ImpedanceNullspace(n) => (&mut n.reference, None),
                    _ => continue,
                };
                for i in 0..reference.len().min(track.to.len()) {
                    reference[i] = track.from[i] + (track.to[i] - track.from[i]) * s;
                }
                if let Some(v) = velocity {
                    for i in 0..v.len().min(track.to.len()) {
                        v[i] = (track.to[i] - track.from[i]) * rate;
                    }
                }
            }
        }
        // Impedance-based nullspace terms reflect the current stiffness of their Cartesian element.
        for (e, plan) in self.elements.iter().enumerate() {
            if let Some(from) = plan.task_stiffness_from {
                let k = match &cdata.params[from] {
                    ElementParams::Cartesian(c) => c.stiffness,
                    _ => continue,
                };
                if let ElementParams::ImpedanceNullspace(n) = &mut cdata.params[e] {
                    n.task_stiffness = k;
                }
            }
        }
    }
}

fn write_interpolated(
    p: &mut ElementParams,
    from_k: &DMatrix<f64>,
    from_b: &DMatrix<f64>,
    to_k: &DMatrix<f64>,
    to_b: &DMatrix<f64>,
    s: f64,
) {
    // Use the element's own storage as the destination to keep the tick allocation-free.
    match p {
        ElementParams::Cartesian(c) => {
            c.stiffness
                .iter_mut()
                .zip(from_k.iter().zip(to_k.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
            c.damping
                .iter_mut()
                .zip(from_b.iter().zip(to_b.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
        }
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            lerp_into(&mut j.stiffness, from_k, to_k, s);
            lerp_into(&mut j.damping, from_b, to_b, s);
        }
        ElementParams::InertiaShaping(i) => {
            i.impedance
                .stiffness
                .iter_mut()
                .zip(from_k.iter().zip(to_k.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
            i.impedance
                .damping
                .iter_mut()
                .zip(from_b.iter().zip(to_b.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
        }
        ElementParams::TwoFrame(_)
        | ElementParams::Field(_)
        | ElementParams::ImpedanceNullspace(_) => {
            let k = from_k[(0, 0)] + (to_k[(0, 0)] - from_k[(0, 0)]) * s;
            let b = from_b[(0, 0)] + (to_b[(0, 0)] - from_b[(0, 0)]) * s;
            match p {
                ElementParams::TwoFrame(t) => (t.stiffness, t.damping) = (k, b),
                ElementParams::Field(f) => (f.stiffness, f.damping) = (k, b),
                ElementParams::ImpedanceNullspace(n) => (n.null_stiffness, n.null_damping) = (k, b),
                _ => {}
            }
        }
    }
}

impl Schedule {
    /// A stable, diff-able JSON form of the schedule: every item with the script line it came from.
    pub fn to_json(&self, model: &Model) -> serde_json::Value {
        use serde_json::json;
        let line = |s: Span| crate::span::line_col(&self.source.text, s.start as usize).0;
        let mat = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|r| m.row(r).iter().copied().collect())
                .collect()
        };
        let elements: Vec<serde_json::Value> = self
            .elements
            .iter()
            .zip(self.controllers[0].spec().elements.iter())
            .map(|(p, spec)| {
                let (k, b) = gains_of(&p.initial);
                json!({
                    "name": p.name,
                    "line": line(p.span),
                    "kind": spec.kind.kind_name(),
                    "arm": p.arm.map(|a| self.arms[a].name.clone()),
                    "initially_active": p.initially_active,
                    "stiffness": mat(&k),
                    "damping": mat(&b),
                    "reference": format!("{:?}", p.reference),
                })
            })
            .collect();
        let spec = self.controllers[0].spec();
        let saturation = |spec: &ControllerSpec| {
            json!({
                "frames": spec.frames.iter().map(|f| json!({"frame": f.name, "limit": format!("{:?}", f.limit)})).collect::<Vec<_>>(),
                "joint_limits": spec.joint_limits,
                "rate_limit_per_tick": spec.rate_limit.as_ref().map(|r| r.max_step.clone()),
            })
        };
        let phases: Vec<serde_json::Value> = self
            .phases
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let own = self.phase_controller.get(k).copied().unwrap_or(0);
                let before = if k == 0 { 0 } else { self.phase_controller[k - 1] };
                let limits = (own != before).then(|| saturation(self.controllers[own].spec()));
                json!({
                    "name": p.name,
                    "line": line(p.span),
                    "duration_s": p.duration,
                    "until": p.until.as_ref().map(|c| json!({"line": line(c.span), "condition": format!("{:?}", c.node)})),
                    "timeout_s": p.timeout,
                    "actions": p.actions.iter().map(|a| json!({"line": line(a.span), "action": format!("{:?}", a.node)})).collect::<Vec<_>>(),
                    "saturation": limits,
                })
            })
            .collect();
        json!({
            "script": self.source.name,
            "task": self.task_name,
            "rate_hz": self.rate_hz,
            "num_dofs": model.num_dofs(),
            "arms": self.arms.iter().map(|a| json!({
                "name": a.name,
                "line": line(a.span),
                "base": model.frame(a.chain.base()).name,
                "tip": a.tip,
                "joints": a.chain.dof_names(model),
            })).collect::<Vec<_>>(),
            "elements": elements,
            "saturation": saturation(spec),
            "phases": phases,
            "probes": self.probes.iter().map(|p| json!({"name": p.name.node, "line": line(p.span), "kind": format!("{:?}", p.kind)})).collect::<Vec<_>>(),
            "objects": self.objects.iter().map(|o| json!({"name": o.name.node, "line": line(o.span), "kind": format!("{:?}", o.kind)})).collect::<Vec<_>>(),
        })
    }
}
