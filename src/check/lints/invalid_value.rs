//! Lint `imp::invalid-value`: a value of the wrong kind or out of range.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags values that have the wrong shape or kind (a string where a pose belongs), or that are out of range (a negative duration, a zero direction, a non-positive limit).
///
/// # Why is this bad?
/// Such values cannot be turned into a controller; running them would fail later, far from the line that caused it.
///
/// # Example
/// ```text
/// phase wait for -2 s { }
/// ```
/// Use instead:
/// ```text
/// phase wait for 2 s { }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::invalid-value",
    severity: Severity::Error,
    summary: "a value of the wrong kind or out of range",
};

/// The cases of this lint; [`InvalidValue::diag`] writes each one's message, label and help.
/// `found` is always what the value is, as [`crate::check::value::Value::describe`] says it.
pub enum InvalidValue<'a> {
    /// `what` needs `wanted` (a phrase such as "a pose").
    Expected {
        what: &'a str,
        wanted: &'a str,
        found: &'a str,
    },
    /// A name of the wrong kind of thing: `want` (as "an arm") was asked for.
    WrongEntity { want: &'a str, found: &'a str },
    /// `what` must be `want` ("positive", "zero or more").
    Bound { what: &'a str, want: &'a str },
    /// `what` must be one of `options` (already quoted and joined).
    Choice { what: &'a str, options: &'a str },
    /// Operands of `op` that do not combine (`a`, `b` describe them).
    Shapes { op: &'a str, a: &'a str, b: &'a str },
    /// A unit after a vector that is not all numbers.
    UnitOnList,
    /// `-` before something that is no number.
    Negate { found: &'a str },
    /// `.reference` of an element of kind `kind`, which is not Cartesian.
    NotCartesianReference { kind: &'a str },
    /// `.corner(N)` on an object of kind `kind`, or with a bad `N`.
    Corner { kind: &'a str },
    /// A member `.member` that `found` does not have.
    Member { found: &'a str, member: &'a str },
    /// A unit after something that cannot take one.
    UnitOn { found: &'a str },
    /// `what` must be a count.
    Count { what: &'a str },
    /// A `diag` argument that is no number or vector.
    DiagArg { found: &'a str },
    /// A `matrix` argument that is no row vector.
    MatrixRow { found: &'a str },
    /// `quat_xyzw(0, 0, 0, 0)`.
    ZeroQuaternion,
    /// A `pose` rotation that is no rotation.
    Rotation { found: &'a str },
    /// A `sqrt` argument that is not a plain number ≥ 0.
    SqrtArg { found: &'a str },
    /// A control rate ≤ 0.
    Rate,
    /// An arm's joint list that leaves out the chain's joints `missing` (joined).
    JointList { arm: &'a str, missing: &'a str },
    /// A cloth grid that is not two whole numbers ≥ 2.
    ClothGrid,
    /// A bar's `from` that is no phase name.
    FromPhase,
    /// An unknown force component `.component`.
    ForceComponent {
        component: &'a str,
        probe: &'a str,
        options: &'a str,
    },
    /// An arm given to `contact_force`, which takes objects and links.
    ArmInContact { arm: &'a str },
    /// A `start` angle outside its joint's URDF limits.
    OutsideLimits {
        joint: &'a str,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// `tension` of something that is no cloth.
    TensionOfNonCloth,
    /// A probe that is no measurement.
    NotAMeasurement,
    /// A component on a probe without components.
    NoComponents { probe: &'a str },
    /// A limit value `what` that is not positive.
    Limit { what: &'a str },
    /// A time `what` that is negative.
    NegativeTime { what: &'a str },
    /// An `until` that is no condition.
    NotACondition,
    /// `repeat N` (or `repeat until C max N`) with N not a whole number from 1 to 1000.
    RepeatCount { found: &'a str, until: bool },
    /// `until time < T` (or `elapsed < T`) on its own.
    TimeBelow { what: &'a str },
    /// `retune` of an element with no gains; its kind gives the message and label.
    NoGains {
        message: &'static str,
        label: &'static str,
    },
    /// A move speed ≤ 0.
    Speed,
    /// `move` on an element without a reference.
    NoReference,
    /// A joint reference moved other than with `to`.
    JointMoveNotTo,
    /// `in tool` after `to` or `through`.
    ToolFrame,
    /// An oscillation direction of zero.
    ZeroDirection,
    /// `from AXIS in plane PLANE` with an axis not in the plane.
    PlaneAxis { from: &'a str, plane: &'a str },
    /// `oscillate` on an element that is not Cartesian.
    OscillateNotCartesian,
    /// A wall whose `normal` is the zero vector.
    ZeroNormal,
    /// `in plane P` with P not two different axes among x, y and z.
    Plane { plane: &'a str },
    /// A pattern's size, turns or duration that is not positive.
    PatternSize { what: &'a str },
    /// A `capture` of something that is no measurement.
    CaptureSource,
    /// A force element's target that is not above 0 N.
    ForceTarget { value: f64 },
    /// A force element's direction of zero length.
    ForceDirection,
    /// `force(E)` on an element `E` of kind `kind`, which has no Cartesian reference to move.
    ForceOn { kind: &'a str },
}

impl InvalidValue<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: String| LINT.diag(message).with_label(span, label);
        let s = |message: &str, label: &str| d(message.into(), label.into());
        match self {
            InvalidValue::Expected {
                what,
                wanted,
                found,
            } => d(
                format!("{what}: expected {wanted}, found {found}"),
                format!("expected {wanted}"),
            ),
            InvalidValue::WrongEntity { want, found } => d(
                format!("expected {want}, found {found}"),
                format!("not {want}"),
            ),
            InvalidValue::Bound { what, want } => {
                d(format!("{what} must be {want}"), format!("not {want}"))
            }
            InvalidValue::Choice { what, options } => d(
                format!("{what}: expected {options}"),
                "not one of the choices".into(),
            ),
            InvalidValue::Shapes { op, a, b } => d(
                format!("cannot {op} {a} and {b}"),
                "these do not combine".into(),
            ),
            InvalidValue::UnitOnList => s(
                "only a vector of numbers can have a unit",
                "not all entries are numbers",
            ),
            InvalidValue::Negate { found } => {
                d(format!("cannot negate {found}"), "not a number".into())
            }
            InvalidValue::NotCartesianReference { kind } => d(
                format!(
                    "only a Cartesian element's reference is a pose; this is a `{kind}` element"
                ),
                "not a Cartesian reference".into(),
            ),
            InvalidValue::Corner { kind } => d(
                if *kind == "cloth" {
                    "a cloth has corners 0 to 3, written `.corner(N)`".to_string()
                } else {
                    format!("only a cloth has corners; this is a {kind}")
                },
                "no such corner".into(),
            )
            .with_help("cloth corners count counter-clockwise from (+x, +y): 0, 1, 2, 3"),
            InvalidValue::Member { found, member } => d(
                format!("{found} has no `.{member}` here"),
                "unknown member".into(),
            )
            .with_help("elements have `.reference`; cloths have `.corner(N)`"),
            InvalidValue::UnitOn { found } => d(
                format!("only numbers, vectors and matrices take a unit, found {found}"),
                "cannot have a unit".into(),
            ),
            InvalidValue::Count { what } => d(
                format!("{what} must be a whole number ≥ 0"),
                "not a count".into(),
            ),
            InvalidValue::DiagArg { found } => d(
                format!("`diag` takes numbers or vectors, found {found}"),
                "not a number".into(),
            ),
            InvalidValue::MatrixRow { found } => d(
                format!("`matrix` takes one vector per row, found {found}"),
                "not a row".into(),
            ),
            InvalidValue::ZeroQuaternion => {
                s("a rotation quaternion cannot be zero", "zero quaternion")
            }
            InvalidValue::Rotation { found } => d(
                format!("expected a rotation, found {found}"),
                "write `quat_xyzw(x, y, z, w)` or `rpy(r, p, y)`".into(),
            ),
            InvalidValue::SqrtArg { found } => d(
                format!("`sqrt` takes a plain number ≥ 0, found {found}"),
                "not a plain number".into(),
            ),
            InvalidValue::Rate => s("the control rate must be positive", "not positive"),
            InvalidValue::JointList { arm, missing } => d(
                format!("arm `{arm}`: the joint list leaves out {missing}"),
                "incomplete joint list".into(),
            )
            .with_help("list every movable joint of the chain once, in the order joint vectors use"),
            InvalidValue::ClothGrid => s(
                "cloth grid: expected two whole numbers ≥ 2, as in `[24, 8]`",
                "not a grid",
            ),
            InvalidValue::FromPhase => s("`from` takes the name of a phase", "not a phase name"),
            InvalidValue::ForceComponent { .. }
            | InvalidValue::OutsideLimits { .. }
            | InvalidValue::ArmInContact { .. }
            | InvalidValue::TensionOfNonCloth
            | InvalidValue::NotAMeasurement
            | InvalidValue::NoComponents { .. } => self.probe_or_robot_diag(span),
            InvalidValue::Limit { what } => {
                d(format!("{what} must be positive"), "not positive".into())
            }
            InvalidValue::NegativeTime { what } => {
                d(format!("{what} cannot be negative"), "negative time".into())
            }
            InvalidValue::NotACondition => s("expected a condition", "not a condition")
                .with_help("write `PROBE > 2 N`, `time > 3 s`, `elapsed > 10 s`, `distance(ELEMENT) < 1 cm` or `settled(ELEMENT)`, joined with `and`, `or` and `not`"),
            InvalidValue::TimeBelow { what } => {
                s(
                    &format!("`until {what} < T` alone holds at once: {what} only grows"),
                    "the phase would end on its first tick",
                )
                .with_help(format!("use `{what} > T`, or join it with `and`"))
            }
            InvalidValue::NoGains { message, label } => s(message, label),
            InvalidValue::Speed => s("a speed must be positive", "not positive"),
            InvalidValue::NoReference => s(
                "only Cartesian and joint elements have a reference to move",
                "no reference",
            ),
            InvalidValue::JointMoveNotTo => {
                s(
                    "joint references move with `to [..] rad` or `through [[..] rad, ...]`",
                    "use `to` or `through`",
                )
            }
            InvalidValue::ZeroDirection => {
                s("an oscillation direction cannot be zero", "zero vector")
            }
            InvalidValue::PlaneAxis { from, plane } => d(
                format!(
                    "`from {from} in plane {plane}`: the axis must be one of the plane's two axes"
                ),
                "not a plane and axis".into(),
            )
            .with_help("write, for example, `angle 85 deg from y in plane zy`"),
            InvalidValue::OscillateNotCartesian => s(
                "only a Cartesian element's reference can oscillate",
                "not Cartesian",
            ),
            InvalidValue::ZeroNormal => s("a wall normal cannot be zero", "zero vector"),
            InvalidValue::ForceTarget { value } => d(
                format!("a force element's target must be above 0 N, found {value} N"),
                "not a pushing force".into(),
            )
            .with_help("the target is the force the tip exerts along `direction`: write, e.g., `target 10 N`"),
            InvalidValue::CaptureSource => s(
                "a capture takes `tip_pose(ARM)`, `tip_position(ARM)` or a probe",
                "not a measurement",
            )
            .with_help("write, e.g., `capture touched = tip_pose(hand)` or `capture z0 = tip_position(hand).z at start`"),
            InvalidValue::ForceDirection => s("a force direction cannot be zero", "zero vector")
                .with_help("write the direction the tip pushes in, e.g. `direction [0, 0, -1]`"),
            InvalidValue::ForceOn { kind } => d(
                format!("`force(...)` moves a Cartesian element's reference; this is a `{kind}` element"),
                "not a Cartesian element".into(),
            )
            .with_help("name a `cartesian` element, e.g. `element press = force(hold) { ... }`"),
            InvalidValue::RepeatCount { .. }
            | InvalidValue::ToolFrame
            | InvalidValue::Plane { .. }
            | InvalidValue::PatternSize { .. } => self.task_diag(span),
        }
    }

    /// [`InvalidValue::diag`] for the cases of the task's constructs: `repeat`, `in tool` and
    /// patterns.
    fn task_diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: String| LINT.diag(message).with_label(span, label);
        let s = |message: &str, label: &str| d(message.into(), label.into());
        match self {
            InvalidValue::RepeatCount { found, until: false } => s(
                &format!("`repeat` needs a whole number of passes from 1 to 1000, found {found}"),
                "not a pass count",
            )
            .with_help("write `repeat 3 { phase ... }`"),
            InvalidValue::RepeatCount { found, until: true } => s(
                &format!(
                    "`repeat until ... max N` needs a whole number of passes from 1 to 1000 as N, found {found}"
                ),
                "not a pass count",
            )
            .with_help("write `repeat until CONDITION max 10 { phase ... }`: at most 10 passes"),
            InvalidValue::ToolFrame => s(
                "`in tool` goes only with `by`: a tool-frame offset from where the reference is",
                "not after `by`",
            )
            .with_help("write `move E.reference by [0, 0, 2 cm] in tool over 1 s`"),
            InvalidValue::Plane { plane } => d(
                format!("`in plane {plane}`: a plane is two different axes among x, y and z"),
                "not a plane".into(),
            )
            .with_help("write, for example, `in plane xy`"),
            InvalidValue::PatternSize { what } => {
                s(&format!("the {what} must be greater than zero"), "not positive").with_help(
                    "write, for example, `spiral E.reference radius 2 cm turns 5 over 10 s in plane xy`",
                )
            }
            _ => s("invalid value", "here"),
        }
    }

    /// [`InvalidValue::diag`] for the probe and robot-setting cases.
    fn probe_or_robot_diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: String| LINT.diag(message).with_label(span, label);
        let s = |message: &str, label: &str| d(message.into(), label.into());
        match self {
            InvalidValue::ForceComponent {
                component,
                probe,
                options,
            } => d(
                format!("`{probe}` has no component `.{component}`"),
                "not a component".into(),
            )
            .with_help(format!("`{probe}` has {options}")),
            InvalidValue::OutsideLimits {
                joint,
                value,
                lower,
                upper,
            } => d(
                format!(
                    "the start of joint `{joint}` is {value:.4} rad, outside its limits [{lower:.4}, {upper:.4}] rad"
                ),
                format!("`{joint}` out of range"),
            )
            .with_help("give a start inside the URDF's <limit lower=.. upper=..> of every joint"),
            InvalidValue::ArmInContact { arm } => d(
                format!("`contact_force` takes scene objects or robot links, and `{arm}` is an arm"),
                "an arm, not an object or a link".into(),
            )
            .with_help(format!(
                "for the force at the arm's tip use `tip_force({arm})`; for one of its links, name the URDF link"
            )),
            InvalidValue::TensionOfNonCloth => s("`tension` measures a cloth", "not a cloth"),
            InvalidValue::NotAMeasurement => s(
                "a probe is a measurement such as `contact_force(cloth, shoe).normal`",
                "not a measurement",
            ),
            InvalidValue::NoComponents { probe } => d(
                format!("`{probe}` is a single number and has no components"),
                "no components here".into(),
            )
            .with_help("components exist on `contact_force`, `tip_force`, `grip_force`, `tip_torque` and `tip_position`"),
            _ => s("invalid value", "here"),
        }
    }
}

/// The cases of this lint about a reference to a frame or an element (kept apart from
/// [`InvalidValue`] so that each `diag` stays short).
pub enum InvalidRef<'a> {
    /// `ARM.frame(..)` whose argument is no string.
    FrameName,
    /// `distance` or `settled` of an element of kind `kind`, which is not Cartesian.
    NotCartesianTip { kind: &'a str },
}

impl InvalidRef<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            InvalidRef::FrameName => LINT
                .diag("expected `ARM.frame(\"LINK\")`")
                .with_label(span, "frame name must be a string"),
            InvalidRef::NotCartesianTip { kind } => LINT
                .diag(format!(
                    "`distance` and `settled` measure a Cartesian element's tip; this is a `{kind}` element"
                ))
                .with_label(span, "not Cartesian"),
        }
    }
}
