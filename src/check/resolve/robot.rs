//! Resolving the `robot` item: its arms, their base and tip frames and their joints.

use super::{NO_SPAN, Resolver, closest};
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unknown_frame::{JointProblem, UnknownFrame};
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::span::{Span, Spanned};
use crate::syntax::ast;

/// Which per-arm robot setting is being read.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Setting {
    Start,
    Armature,
}

impl Resolver<'_> {
    pub(super) fn pick_frame(&mut self, alts: &[ast::Name], arm: &str) -> Spanned<String> {
        let Some(first) = alts.first() else {
            return Spanned::new(String::new(), NO_SPAN);
        };
        let Some(model) = self.model else {
            return first.clone();
        };
        if let Some(found) = alts.iter().find(|a| model.has_frame(&a.node)) {
            return found.clone();
        }
        let span = alts
            .iter()
            .map(|a| a.span)
            .reduce(Span::join)
            .unwrap_or(first.span);
        let names: Vec<String> = alts.iter().map(|a| format!("`{}`", a.node)).collect();
        let suggestion = closest(&first.node, model.link_names());
        let d = UnknownFrame::Frame {
            arm,
            names: &names.join(" | "),
            source: &model.source,
            suggestion,
        }
        .diag(span);
        self.push(d);
        first.clone()
    }

    pub(super) fn robot(&mut self, r: &ast::RobotItem, span: Span) -> Robot {
        let mut arms = Vec::new();
        for a in &r.arms {
            let base = self.pick_frame(&a.node.base, &a.node.name.node);
            let tip = self.pick_frame(&a.node.tip, &a.node.name.node);
            let mut joints = Vec::new();
            if let Some(m) = self.model
                && m.has_frame(&base.node)
                && m.has_frame(&tip.node)
            {
                match m.chain_joints(&base.node, &tip.node) {
                    Some(j) => joints = j,
                    None => {
                        let d = UnknownFrame::NotBelow {
                            arm: &a.node.name.node,
                            tip: &tip.node,
                            base: &base.node,
                            base_span: base.span,
                        }
                        .diag(tip.span);
                        self.push(d);
                    }
                }
            }
            if let Some(list) = &a.node.joints {
                joints = self.explicit_joints(list, &joints, &a.node.name.node);
            }
            // Without a model (or a chain) the first joint vector written sets the DOF.
            self.dof.push((!joints.is_empty()).then_some(joints.len()));
            self.arm_joints.push(joints.clone());
            arms.push(Arm {
                name: a.node.name.clone(),
                base,
                tip,
                tip_alternatives: a.node.tip.iter().map(|t| t.node.clone()).collect(),
                num_dof: joints.len(),
                joints,
                start: None,
                start_written: false,
                armature: None,
                span: a.span,
            });
        }
        let mut rate_hz = 1000.0;
        let mut rate_span = r.name.span;
        for (i, rate) in r.rates.iter().enumerate() {
            if i > 0 {
                let d = DuplicateName::Rate {
                    first: r.rates[0].span,
                }
                .diag(rate.span);
                self.push(d);
                continue;
            }
            if let Some(v) = self.scalar(rate, Dim::FREQUENCY, "the control rate") {
                if v > 0.0 {
                    rate_hz = v;
                } else {
                    let d = InvalidValue::Rate.diag(rate.span);
                    self.push(d);
                }
            }
            rate_span = rate.span;
        }
        self.arm_settings(&r.starts, &mut arms, Setting::Start);
        self.arm_settings(&r.armatures, &mut arms, Setting::Armature);
        let compensate_gravity = self.switch_words(&r.compensate, &["gravity"], "`compensate`");
        let self_collision =
            self.switch_words(&r.self_collision, &["on", "off"], "`self_collision`");
        let bridge = self.bridge(&r.bridges, &arms);
        Robot {
            name: r.name.clone(),
            urdf_candidates: r.sources.clone(),
            urdf_path: self.model.map(|m| m.path.clone()),
            arms,
            rate_hz,
            rate_span,
            compensate_gravity: compensate_gravity.map(|w| w.span),
            self_collision: self_collision.is_some_and(|w| w.node == "on"),
            bridge,
            span,
        }
    }

    /// `compensate WORD` or `self_collision WORD`: each word must be one of `options`; the
    /// first valid one counts, a second one is reported.
    fn switch_words(
        &mut self,
        words: &[ast::Name],
        options: &[&str],
        what: &str,
    ) -> Option<ast::Name> {
        let mut first: Option<ast::Name> = None;
        for w in words {
            let e = Spanned::new(crate::syntax::ast::Expr::Name(w.node.clone()), w.span);
            if self.word(&e, options, what).is_none() {
                continue;
            }
            match &first {
                Some(f) => {
                    let d = DuplicateName::Setting {
                        what,
                        first: f.span,
                    }
                    .diag(w.span);
                    self.push(d);
                }
                None => first = Some(w.clone()),
            }
        }
        first
    }

    /// `start ARM = ..` and `armature ARM = ..`: one value per joint of the arm, in rad (or m
    /// for a prismatic joint's start) and kg·m² (zero or more).
    fn arm_settings(
        &mut self,
        list: &[Spanned<ast::ArmSetting>],
        arms: &mut [Arm],
        which: Setting,
    ) {
        let (dim, what) = match which {
            Setting::Start => (Dim::ANGLE, "the start configuration"),
            Setting::Armature => (Dim::INERTIA, "the armature"),
        };
        for s in list {
            let Some(arm) = self.arm_name(&s.node.arm) else {
                continue;
            };
            let Some(a) = arms.get_mut(arm.0) else {
                continue;
            };
            a.start_written |= matches!(which, Setting::Start);
            let slot = match which {
                Setting::Start => &mut a.start,
                Setting::Armature => &mut a.armature,
            };
            if let Some(first) = slot {
                let d = DuplicateName::Setting {
                    what,
                    first: first.span,
                }
                .diag(s.span);
                self.push(d);
                continue;
            }
            let Some(v) = self.dvec(&s.node.value, dim, what) else {
                continue;
            };
            if a.num_dof > 0 && v.len() != a.num_dof {
                let d = WrongLength::PerJoint {
                    what,
                    arm: &a.name.node,
                    n: a.num_dof,
                    found: v.len(),
                }
                .diag(s.node.value.span);
                self.push(d);
                continue;
            }
            if which == Setting::Armature && v.iter().any(|x| *x < 0.0) {
                let d = InvalidValue::Bound {
                    what: "every armature entry",
                    want: "zero or more",
                }
                .diag(s.node.value.span);
                self.push(d);
                continue;
            }
            if which == Setting::Start
                && let Some(m) = self.model
            {
                for (j, v) in a.joints.iter().zip(v.iter()) {
                    let Some(d) = m.dof_index(j) else { continue };
                    let l = m.dof_limits(d);
                    if *v < l.lower - 1e-9 || *v > l.upper + 1e-9 {
                        let d = InvalidValue::OutsideLimits {
                            joint: j,
                            value: *v,
                            lower: l.lower,
                            upper: l.upper,
                        }
                        .diag(s.node.value.span);
                        self.push(d);
                    }
                }
            }
            if a.num_dof == 0 {
                // No model: the first per-joint vector sets the arm's DOF, as for gains.
                if let Some(slot) = self.dof.get_mut(arm.0)
                    && slot.is_none()
                {
                    *slot = Some(v.len());
                }
            }
            *slot = Some(Spanned::new(v.iter().copied().collect(), s.node.value.span));
        }
    }

    /// Checks a written joint list against the chain's movable joints (when the model is loaded).
    pub(super) fn explicit_joints(
        &mut self,
        list: &[Spanned<String>],
        chain: &[String],
        arm: &str,
    ) -> Vec<String> {
        if let Some(m) = self.model {
            for j in list {
                let problem = if !m.has_joint(&j.node) {
                    Some(JointProblem::NotInUrdf)
                } else if !chain.is_empty() && !chain.contains(&j.node) {
                    Some(JointProblem::NotOnChain)
                } else {
                    None
                };
                if let Some(problem) = problem {
                    let d = UnknownFrame::Joint {
                        arm,
                        joint: &j.node,
                        problem,
                        suggestion: closest(&j.node, chain.iter().map(String::as_str)),
                        chain,
                    }
                    .diag(j.span);
                    self.push(d);
                }
            }
        }
        let missing: Vec<&str> = chain
            .iter()
            .filter(|c| !list.iter().any(|j| &j.node == *c))
            .map(String::as_str)
            .collect();
        if !missing.is_empty() && self.model.is_some() {
            let span = list
                .iter()
                .map(|j| j.span)
                .reduce(Span::join)
                .unwrap_or(NO_SPAN);
            let d = InvalidValue::JointList {
                arm,
                missing: &missing.join(", "),
            }
            .diag(span);
            self.push(d);
        }
        let mut seen: Vec<&str> = Vec::new();
        for j in list {
            if seen.contains(&j.node.as_str()) {
                let d = DuplicateName::Joint { name: &j.node }.diag(j.span);
                self.push(d);
            }
            seen.push(&j.node);
        }
        list.iter().map(|j| j.node.clone()).collect()
    }
}
