//! Resolving `input` items and their uses: the name each declares, what it evaluates to (a
//! pose input is a reference, a float input a number known at run time, a bool input a
//! condition), `stale(NAME)`, comparisons, and an input that stands where its type does not fit.

use super::Resolver;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};
use nalgebra::Vector3;

/// `imp::input-type`: an input used where its type does not fit.
pub(super) fn input_type(span: Span, message: String, help: &str) -> Diagnostic {
    Diagnostic::error("imp::input-type", message)
        .with_label(span, "this input")
        .with_help(help.to_string())
}

impl Resolver<'_> {
    /// The kind an `input` item declares, from its kind word (`None` for an unknown word).
    pub(super) fn input_kind_word(word: &str) -> Option<InputKind> {
        match word {
            "bool" => Some(InputKind::Bool),
            "float" => Some(InputKind::Float),
            "pose" => Some(InputKind::Pose),
            _ => None,
        }
    }

    /// Resolves `input NAME = ros2 KIND "TOPIC" [max_age T]`; a wrong source, kind, topic or
    /// age is `imp::bad-input`.
    pub(super) fn input_item(&mut self, i: &ast::InputItem, span: Span) -> Option<InputDef> {
        let bad = |at: Span, message: String, help: &str| {
            Diagnostic::error("imp::bad-input", message)
                .with_label(at, "here")
                .with_help(help.to_string())
        };
        if i.source.node != "ros2" {
            let d = bad(
                i.source.span,
                format!("unknown input source `{}`", i.source.node),
                "inputs come from ROS 2 topics: `input NAME = ros2 bool \"/topic\"`",
            );
            self.push(d);
            return None;
        }
        let Some(kind) = Self::input_kind_word(&i.kind.node) else {
            let d = bad(
                i.kind.span,
                format!("unknown input type `{}`", i.kind.node),
                "an input is `bool` (std_msgs/Bool), `float` (std_msgs/Float64) or `pose` (geometry_msgs/PoseStamped)",
            );
            self.push(d);
            return None;
        };
        if let Some(why) = crate::rules::topic_problem(&i.topic.node) {
            let d = bad(
                i.topic.span,
                format!("`{}` is not a ROS 2 topic name: {why}", i.topic.node),
                "write an absolute topic such as `\"/operator/go\"`",
            );
            self.push(d);
            return None;
        }
        let max_age = match &i.max_age {
            Some(e) => {
                let v = self.duration(e, "max_age")?;
                if v <= 0.0 {
                    let d = bad(
                        e.span,
                        "an input's `max_age` must be more than zero".into(),
                        "write how old the input may be, such as `max_age 0.5 s`",
                    );
                    self.push(d);
                    return None;
                }
                Some(v)
            }
            None => None,
        };
        Some(InputDef {
            name: i.name.clone(),
            kind,
            topic: i.topic.clone(),
            max_age,
            span,
        })
    }

    /// What an input's name evaluates to: a reference for a pose, a run-time number for a
    /// float, the input itself (a condition) for a bool. `None` when `ent` is no input.
    pub(super) fn input_value(&self, ent: Entity) -> Option<Value> {
        let Entity::Input(i) = ent else {
            return None;
        };
        Some(match self.input_kinds.get(i).copied().flatten() {
            None => Value::Bad,
            Some(InputKind::Bool) => Value::Entity(ent),
            Some(InputKind::Float) => Value::Input {
                read: InputRead {
                    input: InputId(i),
                    axis: None,
                },
                dim: Dim::NONE,
            },
            Some(InputKind::Pose) => Value::Ref(PoseRef {
                base: RefBase::Input {
                    input: InputId(i),
                    position_only: false,
                },
                offset: Vector3::zeros(),
            }),
        })
    }

    /// `.position`, `.x`, `.y` and `.z` of a pose input (`r`).
    pub(super) fn input_member(&self, r: &PoseRef, member: &str) -> Option<Value> {
        let RefBase::Input { input, .. } = r.base else {
            return None;
        };
        let axis = match member {
            "position" => {
                return Some(Value::Ref(PoseRef {
                    base: RefBase::Input {
                        input,
                        position_only: true,
                    },
                    offset: r.offset,
                }));
            }
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        (r.offset == Vector3::zeros()).then_some(Value::Input {
            read: InputRead {
                input,
                axis: Some(axis),
            },
            dim: Dim::LENGTH,
        })
    }

    /// The input an evaluated operand stands for, if any, and whether it is a pose.
    fn input_of(v: &Value) -> Option<(InputId, bool)> {
        match v {
            Value::Entity(Entity::Input(i)) => Some((InputId(*i), false)),
            Value::Input { read, .. } => Some((read.input, false)),
            Value::Ref(PoseRef {
                base: RefBase::Input { input, .. },
                ..
            }) => Some((*input, true)),
            _ => None,
        }
    }

    /// Arithmetic with an input, which is known only at run time: a pose input plus or minus
    /// an offset is a reference (`target + [0, 0, 5 cm]`, left to the reference arithmetic);
    /// anything else is `imp::input-type` (`stiffness knob * kx` is read by the retune itself).
    pub(super) fn input_arith(
        &mut self,
        op: ast::BinOp,
        (a, b): (&Value, &Value),
        (sa, sb): (Span, Span),
    ) -> Option<Value> {
        let (input, pose, span) = match (Self::input_of(a), Self::input_of(b)) {
            (Some((i, p)), _) => (i, p, sa),
            (None, Some((i, p))) => (i, p, sb),
            (None, None) => return None,
        };
        if pose && matches!(op, ast::BinOp::Add | ast::BinOp::Sub) {
            return None;
        }
        let name = self.input_name(input);
        let d = if pose {
            input_type(
                span,
                format!("the pose input `{name}` is used as a number"),
                "a pose input is a reference: `move E.reference to NAME + [0, 0, 5 cm]`; its coordinates are `NAME.x`, `.y`, `.z` in conditions",
            )
        } else {
            input_type(
                span,
                format!(
                    "the input `{name}` is known only at run time and cannot be computed with here"
                ),
                "a float input stands in conditions (`NAME > 0.5`) and scales a retuned gain (`retune E { stiffness NAME * 500 N/m }`)",
            )
        };
        self.push(d);
        Some(Value::Bad)
    }

    pub(super) fn input_name(&self, i: InputId) -> String {
        self.names
            .iter()
            .find(|(_, (e, _))| *e == Entity::Input(i.0))
            .map(|(n, _)| n.clone())
            .unwrap_or_default()
    }

    /// A condition written as an input alone (`go`, `stale(target)`): `Some` with the condition
    /// (`None` inside when it is the wrong input, reported), `None` when `e` is no input.
    pub(super) fn input_test(&mut self, e: &Spanned<Expr>) -> Option<Option<Condition>> {
        if let Expr::Call { callee, args, .. } = &e.node
            && callee.node == "stale"
            && !self.lets.contains_key("stale")
        {
            let input = match args.as_slice() {
                [a] => match self.peek(a) {
                    Value::Bad => None,
                    v => Self::input_of(&v).map(|x| x.0),
                },
                _ => None,
            };
            if input.is_none() {
                let d = Diagnostic::error("imp::input-type", "`stale(...)` takes one input")
                    .with_label(e.span, "not an input")
                    .with_help("write `stale(NAME)` with the name of an `input` item");
                self.push(d);
            }
            return Some(input.map(Condition::Stale));
        }
        if !matches!(e.node, Expr::Name(_) | Expr::Member { .. }) {
            return None;
        }
        let v = self.peek(e);
        let (input, pose) = Self::input_of(&v)?;
        let name = self.input_name(input);
        if let Value::Entity(Entity::Input(_)) = v {
            return Some(Some(Condition::InputTrue(input)));
        }
        let d = if pose {
            input_type(
                e.span,
                format!("the pose input `{name}` is not a condition"),
                "compare one of its coordinates (`NAME.z > 10 cm`), or test `stale(NAME)`",
            )
        } else {
            input_type(
                e.span,
                format!("the float input `{name}` is not a condition"),
                "compare it with a threshold, as in `NAME > 0.5`",
            )
        };
        self.push(d);
        Some(None)
    }

    /// `INPUT > THRESHOLD` (a float input, or a coordinate of a pose input): `Some` with the
    /// condition (`None` inside when reported), `None` when the left side is no input.
    pub(super) fn input_comparison(
        &mut self,
        lhs: &Spanned<Expr>,
        above: bool,
        rhs: &Spanned<Expr>,
    ) -> Option<Option<Condition>> {
        let v = self.peek(lhs);
        let (input, pose) = Self::input_of(&v)?;
        let name = self.input_name(input);
        let read = match v {
            Value::Input { read, dim } => Some((read, dim)),
            _ => None,
        };
        let Some((read, dim)) = read else {
            let d = if pose {
                input_type(
                    lhs.span,
                    format!("the pose input `{name}` is compared as a number"),
                    "compare one of its coordinates: `NAME.x`, `NAME.y` or `NAME.z`",
                )
            } else {
                input_type(
                    lhs.span,
                    format!("the bool input `{name}` is compared with a number"),
                    "a bool input is a condition by itself: `until NAME`, `when not NAME ...`",
                )
            };
            self.push(d);
            return Some(None);
        };
        let what = format!("threshold for `{name}`");
        let threshold = self.scalar(rhs, dim, &what);
        Some(threshold.map(|threshold| Condition::InputCompare {
            read,
            above,
            threshold,
        }))
    }

    /// `stiffness KNOB * VALUE` (or `VALUE * KNOB`) in a retune: the float input that scales
    /// the gain and the value's expression; `None` when the value is not such a product (a
    /// pose or bool input there is reported, and `Some((None, e))` returned).
    pub(super) fn gain_scale<'e>(
        &mut self,
        e: &'e Spanned<Expr>,
    ) -> Option<(Option<InputId>, &'e Spanned<Expr>)> {
        let Expr::Binary {
            op: ast::BinOp::Mul,
            lhs,
            rhs,
        } = &e.node
        else {
            return None;
        };
        for (k, other) in [(&**lhs, &**rhs), (&**rhs, &**lhs)] {
            let v = self.peek(k);
            let Some((input, _)) = Self::input_of(&v) else {
                continue;
            };
            if let Value::Input {
                read: InputRead { axis: None, .. },
                ..
            } = v
            {
                return Some((Some(input), other));
            }
            let name = self.input_name(input);
            let d = input_type(
                k.span,
                format!("only a float input scales a gain, and `{name}` is not one"),
                "declare the scale as `input NAME = ros2 float \"/topic\"`",
            );
            self.push(d);
            return Some((None, other));
        }
        None
    }
}
