//! The typed syntax tree of a `.imp` script; every node keeps the span of its text.

use crate::span::{Span, Spanned};

/// A name as written, with its span.
pub type Name = Spanned<String>;

/// A parsed script: its items in source order, plus the `allow(...)` comments found in it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ast {
    pub items: Vec<Spanned<Item>>,
    pub allows: Vec<Allow>,
    /// Names of items (and arms) that failed to parse, so that uses of them are not reported again.
    pub broken_names: Vec<String>,
    /// Keywords (`robot`, `task`, ...) of items that failed to parse.
    pub broken_kinds: Vec<String>,
}

/// A `# allow(imp::code)` comment: it silences `code` on the next line, or in the whole file
/// when it comes before the first item.
#[derive(Clone, Debug, PartialEq)]
pub struct Allow {
    pub code: String,
    /// 1-based line of the comment.
    pub line: usize,
    pub file_wide: bool,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Let(LetItem),
    Robot(RobotItem),
    Scene(SceneItem),
    Element(ElementItem),
    Probe(ProbeItem),
    Task(TaskItem),
    Sequence(SequenceItem),
    /// `include "FILE"` (the checker reads the file and adds its items).
    Include(Spanned<String>),
    /// `input NAME = ros2 KIND "TOPIC" [max_age T]`.
    Input(InputItem),
}

/// `input NAME = SOURCE KIND "TOPIC" [max_age T]`: a value from outside the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct InputItem {
    pub name: Name,
    /// Where it comes from: `ros2`.
    pub source: Name,
    /// `bool`, `float` or `pose`.
    pub kind: Name,
    pub topic: Spanned<String>,
    pub max_age: Option<Spanned<Expr>>,
}

/// `sequence NAME(PARAM: UNIT, ...) { phase ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceItem {
    pub name: Name,
    pub params: Vec<SeqParam>,
    pub phases: Vec<Spanned<PhaseDecl>>,
}

/// A parameter of a sequence: `dy: cm` (a length) or `n` (a plain number).
#[derive(Clone, Debug, PartialEq)]
pub struct SeqParam {
    pub name: Name,
    /// The unit that gives the parameter's dimension.
    pub unit: Option<Spanned<String>>,
}

/// `run NAME(ARGS)` in a task: the sequence's phases go in before `phases[at]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunAt {
    pub at: usize,
    pub sequence: Name,
    pub args: Vec<Spanned<Expr>>,
    /// The `repeat` block the `run` stands in, if any.
    pub repeat: Option<Repeat>,
    /// The branch of a `parallel` block the `run` stands in, if any.
    pub branch: Option<BranchAt>,
    /// The whole statement.
    pub span: Span,
}

/// Where a phase stands in a `parallel` block: the block and the branch.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchAt {
    /// Which block (numbered from 0 in the task).
    pub block: usize,
    /// Which branch (numbered from 0 in the task, over every block).
    pub index: usize,
    /// The branch's name.
    pub name: Name,
    /// `parallel race`: the block ends when its first branch ends.
    pub race: bool,
    /// The whole block.
    pub span: Span,
}

/// `parallel [race] { branch NAME { ... } ... }` as written (its phases are in
/// [`TaskItem::phases`], marked with their [`BranchAt`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ParallelDecl {
    pub race: bool,
    pub branches: Vec<Name>,
    pub span: Span,
}

/// `let NAME = EXPR`, or `param NAME = EXPR [in [LOW, HIGH]]` (then `param` is set).
#[derive(Clone, Debug, PartialEq)]
pub struct LetItem {
    pub name: Name,
    pub value: Spanned<Expr>,
    /// `Some` for a `param`: a constant whose default `--set NAME=VALUE` replaces.
    pub param: Option<ParamDecl>,
}

/// What a `param` adds to a `let`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// The expression after `in` (a two-entry vector: the lowest and highest value allowed).
    pub bounds: Option<Spanned<Expr>>,
}

/// `robot NAME = urdf(...) { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotItem {
    pub name: Name,
    /// Candidate URDF URIs, tried in order.
    pub sources: Vec<Spanned<String>>,
    pub arms: Vec<Spanned<ArmDecl>>,
    pub rates: Vec<Spanned<Expr>>,
    /// `start ARM = EXPR`, in the order written.
    pub starts: Vec<Spanned<ArmSetting>>,
    /// `armature ARM = EXPR`, in the order written.
    pub armatures: Vec<Spanned<ArmSetting>>,
    /// The word after each `compensate` (only `gravity` is known).
    pub compensate: Vec<Name>,
    /// The word after each `self_collision` (`on` or `off`).
    pub self_collision: Vec<Name>,
    /// The string after each `xacro_args`: `name:=value` arguments for a `.xacro` description.
    pub xacro_args: Vec<Spanned<String>>,
    /// `bridge KIND { ... }` blocks, in the order written.
    pub bridges: Vec<Spanned<BridgeDecl>>,
}

/// `bridge ros2 { SETTING VALUE ... }` in a robot block: how the robot is reached.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeDecl {
    /// The word after `bridge` (only `ros2` is known).
    pub kind: Name,
    pub settings: Vec<Spanned<BridgeSetting>>,
}

/// `SETTING VALUE` or `SETTING ARM = VALUE` inside a `bridge` block.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeSetting {
    pub name: Name,
    /// The arm of a per-arm setting (`wrench_topic hand = ".."`).
    pub arm: Option<Name>,
    pub value: Spanned<Expr>,
}

/// `start ARM = EXPR` or `armature ARM = EXPR` in a robot block.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSetting {
    pub arm: Name,
    pub value: Spanned<Expr>,
}

/// `arm NAME = chain(BASE -> TIP)`; each end may list alternatives `a | b`.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmDecl {
    pub name: Name,
    pub base: Vec<Name>,
    pub tip: Vec<Name>,
    /// `joints("...", ...)` if written.
    pub joints: Option<Vec<Spanned<String>>>,
}

/// `scene { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneItem {
    pub objects: Vec<Spanned<SceneObjectDecl>>,
}

/// `KIND NAME { PROPERTY VALUE ... }` inside a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObjectDecl {
    pub kind: Name,
    pub name: Name,
    pub props: Vec<Property>,
}

/// `PROPERTY VALUE`.
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    pub name: Name,
    pub value: Spanned<Expr>,
}

/// `element NAME = KIND(ARGS) { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementItem {
    pub name: Name,
    pub kind: Name,
    pub args: Vec<Spanned<Expr>>,
    pub props: Vec<Property>,
}

/// `probe NAME = EXPR`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeItem {
    pub name: Name,
    pub value: Spanned<Expr>,
}

/// `task NAME { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskItem {
    pub name: Name,
    /// Limits that hold for the whole task.
    pub limits: Vec<Spanned<LimitStmt>>,
    pub phases: Vec<Spanned<PhaseDecl>>,
    /// `run SEQUENCE(ARGS)` statements, by where they stand among the phases.
    pub runs: Vec<RunAt>,
    /// `parallel` blocks, in the order written.
    pub blocks: Vec<ParallelDecl>,
    /// Task-wide `when COND OUTCOME` guards (each a [`Stmt::React`]).
    pub guards: Vec<Spanned<Stmt>>,
}

/// `phase NAME for .. until .. timeout .. { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseDecl {
    pub name: Name,
    pub duration: Vec<Spanned<Expr>>,
    pub until: Vec<Spanned<Condition>>,
    pub timeout: Vec<Spanned<Expr>>,
    pub stmts: Vec<Spanned<Stmt>>,
    /// `then OUTCOME` after the phase block.
    pub then: Option<Spanned<Outcome>>,
    /// The `repeat` block the phase stands in, if any.
    pub repeat: Option<Repeat>,
    /// The branch of a `parallel` block the phase stands in, if any.
    pub branch: Option<BranchAt>,
    /// A phase of a sequence run by `run`: each parameter and the argument it is bound to.
    pub bind: Vec<(Name, Spanned<Expr>)>,
}

/// A `repeat N { ... }` block: the phases that share `group` run `count` times, in order
/// (`repeat until COND max N`: at most `count` times, until COND holds at the end of a pass).
#[derive(Clone, Debug, PartialEq)]
pub struct Repeat {
    /// Which block (numbered from 0 in the task).
    pub group: usize,
    pub count: Spanned<Expr>,
    /// `until COND`: checked at the end of each pass; when it holds the loop is left.
    pub until: Option<Spanned<Condition>>,
    /// The whole block.
    pub span: Span,
}

/// What happens after a phase or a reaction.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// `goto PHASE`.
    Goto(Name),
    /// `succeed`: the task ends, succeeded.
    Succeed,
    /// `fail "MESSAGE"`: the task ends, failed.
    Fail(String),
}

/// What a reaction reacts to.
#[derive(Clone, Debug, PartialEq)]
pub enum Trigger {
    /// `when COND`: checked every tick.
    When(Box<Spanned<Condition>>),
    /// `on timeout`.
    Timeout,
    /// `on done`: the phase ended by its duration or its `until`.
    Done,
}

/// An end condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// Any of these holds (`or`).
    Any(Vec<Spanned<Condition>>),
    /// All of these hold (`and`).
    All(Vec<Spanned<Condition>>),
    /// `not C`.
    Not(Box<Spanned<Condition>>),
    /// `LHS OP RHS`.
    Compare {
        lhs: Spanned<Expr>,
        op: Spanned<CmpOp>,
        rhs: Spanned<Expr>,
    },
    /// A bare test such as `settled(hold_l)`.
    Test(Spanned<Expr>),
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Gt,
    Ge,
    Lt,
    Le,
}

/// A statement inside a phase.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `when COND OUTCOME`, `on timeout OUTCOME` or `on done OUTCOME`.
    React {
        trigger: Trigger,
        outcome: Spanned<Outcome>,
    },
    Add(Vec<Name>),
    Remove(Vec<Name>),
    Retune {
        targets: Vec<Name>,
        props: Vec<Property>,
        over: Option<Spanned<Expr>>,
    },
    Move {
        targets: Vec<Spanned<Expr>>,
        kind: Spanned<MoveKind>,
        value: Spanned<Expr>,
        timing: Option<Spanned<MoveTiming>>,
        profile: Option<Name>,
    },
    Oscillate {
        targets: Vec<Spanned<Expr>>,
        amplitude: Spanned<Expr>,
        frequency: Spanned<Expr>,
        direction: Spanned<OscDirection>,
        phase_offset: Option<Spanned<Expr>>,
        ramp: Option<Spanned<Expr>>,
    },
    /// `spiral REFS radius R turns N over T in plane PLANE`.
    Spiral {
        targets: Vec<Spanned<Expr>>,
        radius: Spanned<Expr>,
        turns: Spanned<Expr>,
        over: Spanned<Expr>,
        plane: Name,
    },
    /// `lissajous REFS amplitude [A, B] at [F1, F2] in plane PLANE`.
    Lissajous {
        targets: Vec<Spanned<Expr>>,
        amplitude: Spanned<Expr>,
        frequency: Spanned<Expr>,
        plane: Name,
    },
    Grip {
        arm: Name,
        close: Spanned<bool>,
        after: Option<Spanned<Expr>>,
    },
    /// `grip ARM width W [speed V] [force F] [after T]`: a parallel gripper driven to a width.
    GripWidth {
        arm: Name,
        width: Spanned<Expr>,
        speed: Option<Spanned<Expr>>,
        force: Option<Spanned<Expr>>,
        after: Option<Spanned<Expr>>,
    },
    Push {
        arm: Name,
        force: Spanned<Expr>,
        duration: Spanned<Expr>,
        after: Option<Spanned<Expr>>,
    },
    Release {
        object: Name,
        arm: Name,
        after: Option<Spanned<Expr>>,
    },
    RemoveObject {
        object: Name,
        after: Option<Spanned<Expr>>,
    },
    Limit(LimitStmt),
    /// `capture NAME = EXPR [at start|at end]`.
    Capture {
        name: Name,
        value: Spanned<Expr>,
        /// `at start`: taken when the phase starts, not when it ends.
        at_start: bool,
    },
}

/// `to`, `by` or `through`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveKind {
    To,
    By,
    /// `by OFFSET in tool`.
    ByTool,
    /// `to ... in tool` or `through ... in tool` (reported: `in tool` goes with `by`).
    MisplacedTool,
    Through,
}

/// `over D` or `at SPEED`.
#[derive(Clone, Debug, PartialEq)]
pub enum MoveTiming {
    Over(Spanned<Expr>),
    Speed(Spanned<Expr>),
}

/// `along DIR` or `angle A from AXIS in plane PLANE`.
#[derive(Clone, Debug, PartialEq)]
pub enum OscDirection {
    Along(Spanned<Expr>),
    Angle {
        angle: Spanned<Expr>,
        from: Name,
        plane: Name,
    },
}

/// `limit KIND VALUE [on TARGET]`.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitStmt {
    pub kind: Name,
    pub value: Spanned<Expr>,
    pub on: Option<Spanned<Expr>>,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number with an optional unit.
    Number {
        value: f64,
        unit: Option<Spanned<String>>,
    },
    /// `[a, b, ...] unit`.
    Vector {
        items: Vec<Spanned<Expr>>,
        unit: Option<Spanned<String>>,
    },
    Str(String),
    Name(String),
    /// `callee(args)`, with an optional unit after it as in `diag(1, 2) N/m`.
    Call {
        callee: Name,
        args: Vec<Spanned<Expr>>,
        unit: Option<Spanned<String>>,
    },
    /// `base.name` or `base.name(args)`.
    Member {
        base: Box<Spanned<Expr>>,
        name: Name,
        args: Option<Vec<Spanned<Expr>>>,
    },
    Neg(Box<Spanned<Expr>>),
    Binary {
        op: BinOp,
        lhs: Box<Spanned<Expr>>,
        rhs: Box<Spanned<Expr>>,
    },
    /// Stands in for an expression that failed to parse (never produced by a successful parse).
    Error,
}

/// An arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

impl Expr {
    /// The dotted path of a name or member chain without calls, such as `hold_l.reference`.
    pub fn path(&self) -> Option<Vec<&str>> {
        match self {
            Expr::Name(n) => Some(vec![n.as_str()]),
            Expr::Member {
                base,
                name,
                args: None,
            } => {
                let mut p = base.node.path()?;
                p.push(name.node.as_str());
                Some(p)
            }
            _ => None,
        }
    }
}
