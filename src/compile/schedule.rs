//! The immutable schedule a checked program compiles to: the composed controller bound to the robot model, per-element initial parameters and references, and the phases with their actions, all keeping their script spans.

use crate::check::elements::lower::{LowerCx, clamp3, torque_clamp};
use crate::check::program::{
    self as prog, Action, ArmId, Condition, ElementId, LimitKind, LimitTarget, LimitValue,
    MoveTarget, PoseRef, Program, RefBase,
};
use crate::control::{
    ChainSpec, Clamp3, Controller, ControllerSpec, ElementKind as CKind, ElementParams,
    ElementSpec, FrameSpec, RateLimit, RobotBinding, WrenchLimit,
};
use crate::diagnostics::{Diagnostic, SourceFile};
use crate::model::{Chain, Model};
use crate::span::Span;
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

pub use crate::check::elements::lower::RefPlan;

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
    /// `when`, `on timeout` and `on done`, in script order.
    pub reactions: Vec<prog::Reaction>,
    /// `then OUTCOME`.
    pub then: Option<crate::span::Spanned<prog::Outcome>>,
    /// The pass (from 1) of a phase of a `repeat` block.
    pub pass: Option<usize>,
    /// `repeat until COND`: the loop's exit, checked when this phase (a pass's last) ends.
    pub loop_exit: Option<prog::LoopExit>,
    /// The phase's name, with `#PASS` in a `repeat` block (the trace's phase column).
    pub label: String,
    /// The branch (index into [`Schedule::branches`]) of a phase in a parallel block.
    pub branch: Option<usize>,
}

/// One branch of a parallel block: its phases are `first..end` of [`Schedule::phases`].
#[derive(Clone, Debug)]
pub struct BranchPlan {
    pub name: String,
    /// Index into [`Schedule::blocks`].
    pub block: usize,
    pub first: usize,
    pub end: usize,
}

/// A parallel block: branches (`first..end` of [`Schedule::branches`]) that run side by side.
#[derive(Clone, Debug)]
pub struct BlockPlan {
    /// The block ends when its first branch ends (else when every branch has).
    pub race: bool,
    pub branches: std::ops::Range<usize>,
    /// The first phase of the block and the phase after it (their count: the task ends).
    pub first_phase: usize,
    pub end_phase: usize,
    /// The trace's phase column while the block runs (`parallel`, `parallel_2`, ...).
    pub label: String,
}

/// The compiled task: immutable, shared by every backend.
#[derive(Clone, Debug)]
pub struct Schedule {
    pub source: Arc<SourceFile>,
    /// With includes: where each file's text starts in `source` (the joined text), and the
    /// file; `imp compile --emit json` gives lines in their own file. Empty without includes.
    pub files: Vec<(usize, Arc<SourceFile>)>,
    pub task_name: String,
    pub rate_hz: f64,
    /// The robot block's start configuration, armature and switches.
    pub robot: super::robot::RobotPlan,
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
    /// The task's captures (what each measures); their values are in the per-tick data.
    pub captures: Vec<prog::CaptureDef>,
    /// The script's params, with the values this schedule was compiled with.
    pub params: Vec<prog::Param>,
    /// The script's inputs; their values are in the per-tick data, written by the backend.
    pub inputs: Vec<prog::InputDef>,
    /// Each arm's parallel gripper, from the URDF's finger joints (`None`: no finger joints).
    pub grippers: Vec<Option<crate::model::fingers::Fingers>>,
    /// The parallel blocks and their branches, in script order.
    pub blocks: Vec<BlockPlan>,
    pub branches: Vec<BranchPlan>,
    /// The branch whose phases act on each element (`None`: no branch does).
    pub element_branch: Vec<Option<usize>>,
    /// Task-wide `when` guards, checked every tick before the phases' own ends.
    pub guards: Vec<prog::Reaction>,
}

/// The compiler's side of lowering an element: arm plans, and the chains and frame slots that
/// named frames add (each named frame gets its own chain from its arm's base).
struct Slots<'a> {
    arms: &'a [ArmPlan],
    model: &'a Model,
    chains: &'a mut Vec<ChainSpec>,
    model_chains: &'a mut Vec<Chain>,
    frames: &'a mut Vec<FrameSpec>,
    frame_chains: &'a mut Vec<Chain>,
    diags: &'a mut Vec<Diagnostic>,
    span: Span,
    src: &'a Arc<SourceFile>,
}

impl LowerCx for Slots<'_> {
    fn tip_slot(&self, arm: ArmId) -> usize {
        self.arms.get(arm.0).map_or(0, |a| a.tip_slot)
    }

    fn chain(&self, arm: ArmId) -> usize {
        self.arms.get(arm.0).map_or(0, |a| a.control_chain)
    }

    fn num_dof(&self, arm: ArmId) -> usize {
        self.arms.get(arm.0).map_or(0, |a| a.chain.num_dofs())
    }

    fn frame_slot(&mut self, fr: &prog::FrameRef) -> Option<usize> {
        let arm = self.arms.get(fr.arm.0)?;
        let Some(name) = &fr.frame else {
            return Some(arm.tip_slot);
        };
        if let Some(i) = self.frames.iter().position(|f| &f.name == name) {
            return Some(i);
        }
        let base = self.model.frame(arm.chain.base()).name.clone();
        match self.model.chain(&base, name) {
            Ok(ch) => {
                self.chains.push(crate::control::chain_spec(name, &ch));
                self.model_chains.push(ch.clone());
                self.frame_chains.push(ch);
                self.frames.push(FrameSpec {
                    name: name.clone(),
                    chain: self.chains.len() - 1,
                    limit: None,
                    force_step: None,
                });
                Some(self.frames.len() - 1)
            }
            Err(mut d) => {
                d.labels.push(crate::diagnostics::Label {
                    span: self.span,
                    message: String::new(),
                });
                d.source = Some(self.src.clone());
                self.diags.push(d);
                None
            }
        }
    }

    fn report(&mut self, message: String) {
        self.diags
            .push(err("imp::compile-element", self.span, message, self.src));
    }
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
            (LimitKind::ForceRate, LimitTarget::Sum(a)) => {
                let step = match clamp3(&l.value, "force-rate")? {
                    Clamp3::Norm(m) => Clamp3::Norm(m * dt),
                    Clamp3::PerAxis(m) => Clamp3::PerAxis(m.map(|v| v * dt)),
                };
                frames[arms[a.0].tip_slot].force_step = Some(step);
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

impl Schedule {
    /// Lowers a checked program onto a robot model. Every problem is reported with the span of
    /// the script text that caused it.
    pub fn compile(
        program: &Program,
        model: &Model,
        source: Arc<SourceFile>,
    ) -> Result<Schedule, Vec<Diagnostic>> {
        let src = &source;
        let arms = lower_arms(program, model, src)?;
        let Lowered {
            chains,
            model_chains,
            frames,
            frame_chains,
            specs,
            mut plans,
        } = lower_elements(program, model, &arms, src)?;
        let mut diags = link_task_stiffness(&mut plans, src);
        let (limits, phase_limits) = lower_limits(
            program,
            model,
            &arms,
            &chains,
            (frames, specs),
            src,
            &mut diags,
        );
        if !diags.is_empty() {
            return Err(diags);
        }
        let (spec, controllers, phase_controller) =
            build_controllers(model.num_dofs(), chains, limits, phase_limits, src)?;
        let binding = RobotBinding::new(model, &spec, model_chains, frame_chains)
            .map_err(|e| vec![e.to_diagnostic().with_source(src.clone())])?;
        let ref_order = reference_order(program, &plans, src)?;
        let probes = lower_probes(program, model, &arms, src)?;
        Ok(Schedule {
            source: source.clone(),
            files: Vec::new(),
            task_name: program.task.name.node.clone(),
            rate_hz: program.robot.rate_hz,
            robot: super::robot::plan_robot(&program.robot, &arms, model),
            arms,
            controllers,
            phase_controller,
            binding,
            elements: plans,
            phases: phase_plans(program),
            probes,
            objects: program.objects.clone(),
            ref_order,
            max_waypoints: max_waypoints(program),
            captures: program.task.captures.clone(),
            inputs: program.inputs.clone(),
            grippers: program
                .robot
                .arms
                .iter()
                .map(|a| crate::model::fingers::Fingers::find(model, &a.tip.node))
                .collect(),
            params: program.params.clone(),
            blocks: Vec::new(),
            branches: Vec::new(),
            element_branch: Vec::new(),
            guards: program.task.guards.clone(),
        }
        .with_branches(program))
    }

    /// The line and text of a span of the script, for fault messages (`shoeshine.imp:42`).
    pub fn locate(&self, span: Span) -> String {
        let (line, _) = crate::span::line_col(&self.source.text, span.start as usize);
        format!("{}:{line}", self.source.name)
    }
}

/// Arms: one model chain each; the tip is the first alternative the model has.
fn lower_arms(
    program: &Program,
    model: &Model,
    src: &Arc<SourceFile>,
) -> Result<Vec<ArmPlan>, Vec<Diagnostic>> {
    let mut diags = Vec::new();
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
    if diags.is_empty() {
        Ok(arms)
    } else {
        Err(diags)
    }
}

/// The probes, each `joint_position` bound to its model coordinate (a joint of its arm's chain).
fn lower_probes(
    program: &Program,
    model: &Model,
    arms: &[ArmPlan],
    src: &Arc<SourceFile>,
) -> Result<Vec<prog::Probe>, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let mut probes = program.probes.clone();
    for p in &mut probes {
        let prog::ProbeKind::JointPosition { arm, joint, dof } = &mut p.kind else {
            continue;
        };
        let on_chain = |d: usize| arms.get(arm.0).is_some_and(|a| a.chain.dofs().contains(&d));
        match model.find_dof(joint) {
            Ok(d) if on_chain(d) => *dof = Some(d),
            Ok(_) => diags.push(
                err(
                    "imp::unknown-frame",
                    p.span,
                    format!("joint `{joint}` is not a movable joint of this arm's chain"),
                    src,
                )
                .with_help("name a joint between the arm's base and tip"),
            ),
            Err(d) => diags.push(
                d.with_label(p.span, "in this probe")
                    .with_source(src.clone()),
            ),
        }
    }
    if diags.is_empty() {
        Ok(probes)
    } else {
        Err(diags)
    }
}

/// The elements lowered onto the arms, with the chains and frame slots they added.
struct Lowered {
    chains: Vec<ChainSpec>,
    model_chains: Vec<Chain>,
    frames: Vec<FrameSpec>,
    frame_chains: Vec<Chain>,
    specs: Vec<ElementSpec>,
    plans: Vec<ElementPlan>,
}

/// Each element kind lowers itself (`check/elements`); named frames get their slots here, after
/// one chain and one tip frame per arm.
fn lower_elements(
    program: &Program,
    model: &Model,
    arms: &[ArmPlan],
    src: &Arc<SourceFile>,
) -> Result<Lowered, Vec<Diagnostic>> {
    let mut diags = Vec::new();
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
            force_step: None,
        })
        .collect();
    let mut frame_chains: Vec<Chain> = model_chains.clone();
    let mut specs = Vec::new();
    let mut plans = Vec::new();
    for el in program.elements.iter() {
        let span = el.span;
        let mut slots = Slots {
            arms,
            model,
            chains: &mut chains,
            model_chains: &mut model_chains,
            frames: &mut frames,
            frame_chains: &mut frame_chains,
            diags: &mut diags,
            span,
            src,
        };
        match el.kind.lower(&el.name.node, &el.saturation, &mut slots) {
            Ok(l) => {
                specs.push(ElementSpec {
                    name: el.name.node.clone(),
                    kind: l.kind,
                });
                plans.push(ElementPlan {
                    name: el.name.node.clone(),
                    span,
                    arm: l.arm,
                    initial: l.params,
                    reference: l.reference,
                    initially_active: false,
                    task_stiffness_from: None,
                });
            }
            Err(m) => diags.push(err("imp::compile-element", span, m, src)),
        }
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    Ok(Lowered {
        chains,
        model_chains,
        frames,
        frame_chains,
        specs,
        plans,
    })
}

/// An element that reflects a task's stiffness (an impedance-based nullspace) reflects the
/// first task on its arm (a Cartesian element; see `ElementLaw::task_stiffness`); one without
/// such an element is an error.
fn link_task_stiffness(plans: &mut [ElementPlan], src: &Arc<SourceFile>) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    for i in 0..plans.len() {
        if plans[i].initial.reflected_task_stiffness_mut().is_some() {
            let arm = plans[i].arm;
            let from = plans
                .iter()
                .position(|p| p.arm == arm && p.initial.task_stiffness().is_some());
            if from.is_none() {
                diags.push(err(
                    "imp::compile-element",
                    plans[i].span,
                    format!(
                        "impedance-based nullspace `{}` needs a Cartesian element on the same arm",
                        plans[i].name
                    ),
                    src,
                ));
            }
            plans[i].task_stiffness_from = from;
        }
    }
    diags
}

/// Task-wide limits on top of the URDF effort limits (applied to the tip `frames` and element
/// `specs`), and for each phase the limits in force when it adds some (`None` when it adds
/// none): a limit in a phase holds from that phase on. Problems are added to `diags`.
fn lower_limits(
    program: &Program,
    model: &Model,
    arms: &[ArmPlan],
    chains: &[ChainSpec],
    (frames, specs): (Vec<FrameSpec>, Vec<ElementSpec>),
    src: &Arc<SourceFile>,
    diags: &mut Vec<Diagnostic>,
) -> (LimitSet, Vec<Option<LimitSet>>) {
    let effort = model.effort_limits();
    let dt = 1.0 / program.robot.rate_hz;
    let mut limits = LimitSet {
        frames,
        specs,
        joint_limits: effort.clone(),
        rate_limit: None,
    };
    for lim in &program.task.limits {
        if let Err(m) = limits.apply(&lim.node, arms, chains, &effort, dt) {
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
                if let Err(m) = current.apply(l, arms, chains, &effort, dt) {
                    diags.push(err("imp::compile-limit", a.span, m, src));
                }
            }
        }
        phase_limits.push(changed.then(|| current.clone()));
    }
    (limits, phase_limits)
}

/// One controller for the task-wide limits and one more for each phase that adds limits (same
/// layout, so the tick's data fits them all), and the controller of each phase. Also returns
/// the first controller's spec, which the robot binding is made from.
fn build_controllers(
    num_dof: usize,
    chains: Vec<ChainSpec>,
    limits: LimitSet,
    phase_limits: Vec<Option<LimitSet>>,
    src: &Arc<SourceFile>,
) -> Result<(ControllerSpec, Vec<Controller>, Vec<usize>), Vec<Diagnostic>> {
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
    Ok((spec, controllers, phase_controller))
}

/// The most waypoints any move has (at least 1), so the tick can size its buffers once.
fn max_waypoints(program: &Program) -> usize {
    program
        .task
        .phases
        .iter()
        .flat_map(|p| p.actions.iter())
        .map(|a| match &a.node {
            Action::Move { motion, .. } => match &motion.target {
                MoveTarget::Through(pts) => pts.len(),
                MoveTarget::JointsThrough(qs) => qs.len(),
                _ => 1,
            },
            _ => 0,
        })
        .max()
        .unwrap_or(0)
        .max(1)
}

/// The phases as the runtime sequences them.
fn phase_plans(program: &Program) -> Vec<PhasePlan> {
    program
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
            reactions: p.reactions.clone(),
            then: p.then.clone(),
            pass: p.pass,
            loop_exit: p.loop_exit.clone(),
            label: match p.pass {
                Some(k) => format!("{}#{k}", p.name.node),
                None => p.name.node.clone(),
            },
            branch: None,
        })
        .collect()
}

impl Schedule {
    /// Fills in the parallel blocks, their branches and which branch owns each element.
    fn with_branches(mut self, program: &Program) -> Schedule {
        self.element_branch = vec![None; self.elements.len()];
        for (bi, b) in program.task.blocks.iter().enumerate() {
            let start = self.branches.len();
            for br in &b.branches {
                let gi = self.branches.len();
                for k in br.first..br.end {
                    self.phases[k].branch = Some(gi);
                    for a in &self.phases[k].actions {
                        if let Some(e) = a.node.element()
                            && let Some(x) = self.element_branch.get_mut(e)
                        {
                            *x = Some(gi);
                        }
                    }
                }
                self.branches.push(BranchPlan {
                    name: br.name.node.clone(),
                    block: bi,
                    first: br.first,
                    end: br.end,
                });
            }
            self.blocks.push(BlockPlan {
                race: b.race,
                branches: start..self.branches.len(),
                first_phase: b.first(),
                end_phase: b.end(),
                label: match bi {
                    0 => "parallel".to_string(),
                    k => format!("parallel_{}", k + 1),
                },
            });
        }
        self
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
