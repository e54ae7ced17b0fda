//! Lint `imp::bar-misfit`: a bar that bolts while the hands are not its length apart.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Follows where each arm's tip is headed phase by phase (the reference of its stiffest
/// Cartesian element, else the joint reference of its joint element, through the model's
/// forward kinematics, from the robot block's `start`), and flags a `bar … from PHASE` whose
/// hands are then more than 2 cm from the bar's `length` apart. Where it cannot tell (no model,
/// a reference on a scene object, a tool-frame move), it says nothing; the simulator checks the
/// real gap again when the bar bolts (`imp::sim::bar-misfit`).
///
/// # Why is this bad?
/// A bar bolts the hands where they are. At the wrong gap the closed chain starts strained:
/// both arms push against the bar from the first tick, and every figure measured through the
/// linkage is off.
///
/// # Example
/// ```text
/// bar linkage { between [left, right]  mass 0.265 kg  length 27 cm  from bolt }
/// let x0_l = pose([0.80, 0.20, 0.21] m, down)   # hands 40 cm apart
/// ```
/// Use instead:
/// ```text
/// let x0_l = pose([0.80, 0.135, 0.21] m, down)  # hands 27 cm apart, as the bar
/// ```
pub const LINT: Lint = Lint {
    code: "imp::bar-misfit",
    severity: Severity::Warning,
    summary: "a bar that bolts while the hands are not its length apart",
};

/// How far (m) the hands may be from a bar's length when it bolts (shared with the simulator).
pub use crate::rules::BAR_FIT_TOLERANCE;

// ---- checks ----

use super::LintContext;
use crate::check::RobotModel;
use crate::check::elements::{Hold, Reference};
use crate::check::program::{
    Action, ElementKind, JointRef, MoveTarget, ObjectKind, PoseRef, Program, RefBase,
};
use crate::diagnostics::Diagnostic;
use crate::model::{Data, calc_forward_kinematics};
use nalgebra::{DVector, IsometryMatrix3, Point3};

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let Some(model) = cx.model else {
        return;
    };
    let bars: Vec<_> = cx
        .program
        .objects
        .iter()
        .filter_map(|o| match &o.kind {
            ObjectKind::Bar {
                between,
                length,
                attach_phase: Some(p),
                ..
            } => Some((o, *between, *length, *p)),
            _ => None,
        })
        .collect();
    if bars.is_empty() {
        return;
    }
    let Some(mut t) = Tracker::new(cx.program, model) else {
        return;
    };
    for (k, phase) in cx.program.task.phases.iter().enumerate() {
        for (obj, [a, b], length, _) in bars.iter().filter(|b| b.3 == k) {
            let (Some(pa), Some(pb)) = (t.tip[a.0], t.tip[b.0]) else {
                continue;
            };
            let gap = (pa - pb).norm();
            if (gap - length).abs() > BAR_FIT_TOLERANCE {
                out.push(
                    LINT.diag(format!(
                        "bar `{}` bolts at the start of phase `{}` with the hands about {:.1} cm apart, but it is {:.1} cm long",
                        obj.name.node,
                        phase.name.node,
                        gap * 100.0,
                        length * 100.0
                    ))
                    .with_label(obj.span, "bolted here")
                    .with_label(phase.name.span, "the hands' references put them apart")
                    .with_help(format!(
                        "move the hands' references {:.1} cm apart before phase `{}`",
                        length * 100.0,
                        phase.name.node
                    )),
                );
            }
        }
        t.run_phase(&phase.actions);
    }
}

/// Where each arm's tip is headed, in the model's root frame (m).
struct Tracker<'a> {
    program: &'a Program,
    model: &'a RobotModel,
    data: Data,
    /// Each arm's base placement and tip frame in the model.
    arms: Vec<(IsometryMatrix3<f64>, crate::model::FrameId)>,
    /// Each arm's DOFs in the model's `q`.
    dofs: Vec<Vec<usize>>,
    /// The estimated configuration (`None` once a Cartesian element took over an arm).
    q: Vec<Option<DVector<f64>>>,
    tip: Vec<Option<Point3<f64>>>,
    active: Vec<bool>,
    /// A Cartesian element's reference position (root frame), or a joint element's angles.
    cart: Vec<Option<Point3<f64>>>,
    joint: Vec<Option<DVector<f64>>>,
}

impl<'a> Tracker<'a> {
    fn new(program: &'a Program, model: &'a RobotModel) -> Option<Self> {
        let mut q0 = vec![0.0; model.num_dofs()];
        let mut dofs = Vec::new();
        for arm in &program.robot.arms {
            let d: Vec<usize> = arm
                .joints
                .iter()
                .map(|j| model.dof_index(j))
                .collect::<Option<_>>()?;
            if let Some(s) = &arm.start {
                for (&i, &v) in d.iter().zip(&s.node) {
                    q0[i] = v;
                }
            }
            dofs.push(d);
        }
        let mut data = Data::new(model);
        calc_forward_kinematics(model, &mut data, &q0);
        let mut arms = Vec::new();
        for arm in &program.robot.arms {
            let base = model.frame_id(&arm.base.node)?;
            let tip = model.frame_id(&arm.tip.node)?;
            arms.push((*data.frame_placement(base), tip));
        }
        let n = program.elements.len();
        let mut t = Tracker {
            program,
            model,
            data,
            tip: vec![None; arms.len()],
            q: dofs
                .iter()
                .map(|d| Some(DVector::from_iterator(d.len(), d.iter().map(|&i| q0[i]))))
                .collect(),
            arms,
            dofs,
            active: vec![false; n],
            cart: vec![None; n],
            joint: vec![None; n],
        };
        for a in 0..t.arms.len() {
            t.tip[a] = t.q[a].clone().map(|q| t.fk(a, &q));
        }
        Some(t)
    }

    /// The tip of arm `a` at its joint angles `q` (the other joints where they start).
    fn fk(&mut self, a: usize, q: &DVector<f64>) -> Point3<f64> {
        let mut full = vec![0.0; self.model.num_dofs()];
        for (&i, &v) in self.dofs[a].iter().zip(q.iter()) {
            full[i] = v;
        }
        calc_forward_kinematics(self.model, &mut self.data, &full);
        Point3::from(self.data.frame_placement(self.arms[a].1).translation.vector)
    }

    /// A Cartesian reference of an element on arm `a`, in the root frame.
    fn resolve(&self, a: usize, r: &PoseRef) -> Option<Point3<f64>> {
        let base = &self.arms[a].0;
        let at = match &r.base {
            RefBase::Fixed(p) => base * Point3::from(p.position),
            RefBase::Start => self.tip[a]?,
            RefBase::Element(e) => self.cart.get(e.0).copied().flatten()?,
            RefBase::ObjectPoint { .. } | RefBase::Capture { .. } | RefBase::Input { .. } => {
                return None;
            }
        };
        Some(at + base.rotation * r.offset)
    }

    fn run_phase(&mut self, actions: &[crate::span::Spanned<Action>]) {
        let elements = &self.program.elements;
        for a in actions {
            match &a.node {
                Action::Add(e) => {
                    let Some(arm) = elements[e.0].kind.arm().map(|x| x.0) else {
                        continue;
                    };
                    self.active[e.0] = true;
                    match elements[e.0].kind.reference() {
                        Reference::Pose(r) => self.cart[e.0] = self.resolve(arm, r),
                        Reference::Joint(JointRef::Fixed(q)) => self.joint[e.0] = Some(q.clone()),
                        Reference::Joint(JointRef::Start) => self.joint[e.0] = self.q[arm].clone(),
                        Reference::None => {}
                    }
                }
                Action::Remove(e) => self.active[e.0] = false,
                Action::Move { element, motion } => {
                    let Some(arm) = elements[element.0].kind.arm().map(|x| x.0) else {
                        continue;
                    };
                    let base = self.arms[arm].0;
                    let e = element.0;
                    match &motion.target {
                        MoveTarget::To(r) => self.cart[e] = self.resolve(arm, r),
                        MoveTarget::Position(p) => self.cart[e] = Some(base * Point3::from(*p)),
                        MoveTarget::By(d) => {
                            self.cart[e] = self.cart[e].map(|c| c + base.rotation * d);
                        }
                        MoveTarget::ByTool(_) => self.cart[e] = None,
                        MoveTarget::Rotate(_) => {}
                        MoveTarget::Through(ps) => {
                            self.cart[e] = ps.last().map(|p| base * Point3::from(*p));
                        }
                        MoveTarget::Joints(q) => self.joint[e] = Some(q.clone()),
                        MoveTarget::JointsThrough(qs) => self.joint[e] = qs.last().cloned(),
                    }
                }
                // Oscillations and patterns end back at their centre; the other actions do
                // not move references.
                _ => {}
            }
        }
        for arm in 0..self.arms.len() {
            self.settle(arm);
        }
    }

    /// Where arm `arm` ends the phase: at the reference of its stiffest active element that
    /// holds the tip ([`Hold::Tip`], a `cartesian` element), else at the angles of its first
    /// one that holds the joints ([`Hold::Joints`], a `joint` element). The other kinds push
    /// the tip but hold it nowhere, and nullspace terms do not move it.
    fn settle(&mut self, arm: usize) {
        let on_arm = |k: &ElementKind| k.arm().map(|a| a.0) == Some(arm);
        let elements = &self.program.elements;
        let stiffest = (0..elements.len())
            .filter(|&e| self.active[e] && on_arm(&elements[e].kind))
            .filter_map(|e| match elements[e].kind.hold() {
                Hold::Tip { stiffness, .. } => {
                    Some((e, stiffness.fixed_view::<3, 3>(0, 0).trace()))
                }
                Hold::Joints { .. } | Hold::Nullspace { .. } | Hold::Nowhere => None,
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((e, _)) = stiffest {
            self.tip[arm] = self.cart[e];
            self.q[arm] = None;
            return;
        }
        let joint = (0..elements.len()).find(|&e| {
            self.active[e]
                && on_arm(&elements[e].kind)
                && matches!(elements[e].kind.hold(), Hold::Joints { .. })
        });
        if let Some(e) = joint {
            let q = self.joint[e].clone();
            self.tip[arm] = q.as_ref().map(|q| self.fk(arm, q));
            self.q[arm] = q;
        }
    }
}
