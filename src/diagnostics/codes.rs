//! Every diagnostic code that is not a lint, with a one-line meaning. The lint codes are in
//! [`crate::check::lints::ALL`]; together the two lists name every code imp raises, and
//! `docs/errors.md` (here) or `docs/lints.md` (lints) documents each one (`tests/codes.rs`).

/// A diagnostic code and what it means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Code {
    pub code: &'static str,
    pub meaning: &'static str,
}

const fn code(code: &'static str, meaning: &'static str) -> Code {
    Code { code, meaning }
}

/// Every non-lint code, grouped by the stage that raises it, in the order of docs/errors.md.
pub const ALL: &[Code] = &[
    // Input and the command line.
    code("imp::unreadable-input", "the script file cannot be read"),
    code("imp::bad-rate", "`--rate` is outside 1 to 100000 Hz"),
    code(
        "imp::bad-option",
        "a command-line option is missing or out of range",
    ),
    code(
        "imp::bad-scene",
        "the scene script given to `imp sim-serve` did not load",
    ),
    code(
        "imp::backend-unavailable",
        "the command needs a backend this build leaves out",
    ),
    code(
        "imp::load-failed",
        "a script did not load and no error says why",
    ),
    code("imp::emit", "the compiled schedule cannot be serialised"),
    code(
        "imp::fmt-unstable",
        "`imp fmt` refused a script whose formatted text would not parse the same",
    ),
    code("imp::safe-stop", "a run ended in a safe stop"),
    code(
        "imp::rt-setup",
        "`--rt-priority` or `--cpu` could not be applied (no permission, or out of range)",
    ),
    code(
        "imp::task-failed",
        "the task ended with `fail \"MESSAGE\"` (`imp run` exits with status 1)",
    ),
    // Script parameters (`param` and `--set`).
    code(
        "imp::unknown-param",
        "`--set NAME=VALUE` names no param of the script",
    ),
    code(
        "imp::set-let",
        "`--set` names a `let`, which only a `param` would let it change",
    ),
    code(
        "imp::bad-set-value",
        "a `--set` value is not a number or vector in the script's units",
    ),
    code(
        "imp::param-mismatch",
        "a `--set` value has another unit or length than the param's default",
    ),
    code(
        "imp::param-out-of-bounds",
        "a param's default or `--set` value is outside its `in [LOW, HIGH]`",
    ),
    code(
        "imp::bad-param",
        "a param's default is not a number or vector, or its bounds are not `[LOW, HIGH]` in its unit",
    ),
    // Inputs from outside and parallel grippers.
    code(
        "imp::bad-input",
        "an `input` has an unknown source or type, a bad topic or a bad `max_age`",
    ),
    code(
        "imp::input-type",
        "an input stands where its type does not fit (a condition, a number, arithmetic)",
    ),
    code(
        "imp::unknown-input",
        "`--input NAME=VALUE@TIME` names no input of the script",
    ),
    code(
        "imp::bad-input-value",
        "an `--input` value does not fit the input's type, or its time is not a duration",
    ),
    code(
        "imp::no-fingers",
        "`grip ARM width ...` on an arm whose URDF has no finger joints",
    ),
    code(
        "imp::grip-out-of-range",
        "a `grip` width, speed or force outside what the finger joints allow",
    ),
    code(
        "imp::ros2::no-gripper-action",
        "`grip ARM width ...` on ROS 2 for an arm with no gripper action in the bridge block",
    ),
    // Robot models (URDF).
    code("imp::urdf-unreadable", "the URDF file cannot be read"),
    code(
        "imp::urdf-not-found",
        "a `package://` or file URI does not resolve to a URDF",
    ),
    code(
        "imp::urdf-parse",
        "the URDF is not valid XML or not a valid URDF",
    ),
    code("imp::urdf-empty", "the URDF has no link"),
    code(
        "imp::xacro-missing",
        "a `.xacro` description needs the PyPI package `xacro`, which the Python does not have",
    ),
    code(
        "imp::xacro-failed",
        "xacro could not expand a `.xacro` description (its own message follows)",
    ),
    code(
        "imp::chain-without-joints",
        "`imp new` was given a chain with no movable joint",
    ),
    code("imp::urdf-duplicate-link", "two links share a name"),
    code("imp::urdf-duplicate-joint", "two joints share a name"),
    code(
        "imp::urdf-unknown-link",
        "a joint names a parent or child link that does not exist",
    ),
    code(
        "imp::urdf-two-parents",
        "a link is the child of two joints, so the URDF is not a tree",
    ),
    code(
        "imp::urdf-unsupported-joint",
        "a joint type other than fixed, revolute, continuous or prismatic",
    ),
    code(
        "imp::urdf-bad-number",
        "a joint origin is not finite or a joint limit is NaN",
    ),
    code("imp::urdf-bad-axis", "a joint axis has no direction"),
    code(
        "imp::urdf-cycle",
        "the joints form a cycle, so there is no root link",
    ),
    code(
        "imp::urdf-many-roots",
        "the links form several separate trees",
    ),
    code(
        "imp::urdf-bad-mimic",
        "a mimic joint follows an unknown or a fixed joint",
    ),
    code(
        "imp::urdf-bad-inertia",
        "a link has a negative mass or an invalid inertia",
    ),
    code(
        "imp::unknown-joint",
        "a joint named by the caller is not in the model",
    ),
    code(
        "imp::chain-not-ancestor",
        "a chain's base is not on the path from the root to its tip",
    ),
    code(
        "imp::collision-mesh-unreadable",
        "a URDF collision mesh cannot be read; the simulator leaves that link without collisions",
    ),
    // `imp sweep`.
    code(
        "imp::sweep-unknown-param",
        "a `--grid` or `--vary` names no param of the script",
    ),
    code(
        "imp::sweep-bad-spec",
        "a `--grid` or `--vary` is malformed: its range, list, distribution or entry",
    ),
    code(
        "imp::sweep-unit",
        "a `--grid` or `--vary` number has another unit than its param, or none where the param has one",
    ),
    code("imp::sweep-empty-grid", "a `--grid` holds no value"),
    code(
        "imp::sweep-redraw",
        "a `--vary` distribution gave no draw within its param's bounds in 1000 tries",
    ),
    code(
        "imp::sweep-out",
        "the `--out` folder cannot be written, or holds another sweep",
    ),
    code(
        "imp::sweep-no-sbatch",
        "`--engine slurm` found no `sbatch` on the PATH",
    ),
    code(
        "imp::sweep-slurm",
        "Slurm refused the job array, or some of its shards left runs without a row",
    ),
    // `imp analyze`.
    code("imp::analyze-bad-task", "an unknown task axis in `--task`"),
    code(
        "imp::analyze-count",
        "a list of values does not have one entry per joint or axis",
    ),
    code("imp::analyze-duplicate-joint", "a joint is listed twice"),
    code("imp::analyze-bad-number", "a value is not a finite number"),
    code(
        "imp::analyze-singular",
        "a requested quantity is undefined at a singular pose",
    ),
    // Compiling a checked script.
    code(
        "imp::compile-element",
        "an element cannot be lowered onto the robot model",
    ),
    code(
        "imp::compile-limit",
        "a limit cannot be lowered onto the controller",
    ),
    // Running and reporting.
    code("imp::report-io", "a report file cannot be written"),
    code(
        "imp::record-io",
        "the `--record` MCAP file cannot be created or written",
    ),
    code(
        "imp::live-io",
        "the `--live` or `imp view` server cannot listen on its address",
    ),
    code(
        "imp::no-force-sensor",
        "an inertia or force element needs a tip force/torque reading the backend does not have",
    ),
    code(
        "imp::feedback",
        "the dynamics for force feedback could not be computed",
    ),
    code("imp::report-plot", "a report plot cannot be drawn"),
    code(
        "imp::host-joints",
        "an embedded controller's joint names do not fit the script's robot",
    ),
    code(
        "imp::host-event",
        "an embedded controller was scheduled an event only the host can carry out",
    ),
    code(
        "imp::host-tick",
        "a host's tick was refused: a wrong length, a non-finite value, or time that did not advance",
    ),
    // Experiments.
    code("imp::sysid", "simulated system identification failed"),
    code("imp::singularity", "the singularity experiment failed"),
    code("imp::reproduce", "regenerating docs/reproduction.md failed"),
    // The ROS 2 bridge.
    code(
        "imp::ros2",
        "a ROS 2 backend fault whose diagnostic carries no fixed code",
    ),
    code(
        "imp::ros2-bad-config",
        "the bridge configuration is invalid",
    ),
    code(
        "imp::ros2-dds-setup",
        "DDS participants, topics or endpoints cannot be created",
    ),
    code(
        "imp::ros2-no-robot",
        "no robot answered, or it sent no fresh joint state, in time",
    ),
    code(
        "imp::ros2-start-mismatch",
        "the robot's first measured state is farther from the script's start than the tolerance",
    ),
    code(
        "imp::ros2-missing-joint",
        "the robot's first state lacks a joint the run requires (`--require-joint`, `require_joint`)",
    ),
    code(
        "imp::ros2-second-writer",
        "a second writer publishes on a topic the bridge takes from one writer only",
    ),
    code(
        "imp::ros2-robot-restarted",
        "the robot's state writer was replaced mid-run (a restarted driver or simulator)",
    ),
    code(
        "imp::ros2-hold-switch",
        "the hand-over to the robot's own hold controller cannot be set up or did not happen",
    ),
    code(
        "imp::ros2-clock-stopped",
        "under simulation time, `/clock` stopped or never started",
    ),
    code(
        "imp::ros2-security",
        "a DDS Security keystore, enclave or file cannot be used, or its permissions refuse a topic",
    ),
    code(
        "imp::ros2-bad-wrench",
        "a force/torque reading cannot be used: unknown frame, NaN, or undecodable",
    ),
    code(
        "imp::ros2-bad-input",
        "an input's message cannot be used: undecodable, NaN, or a zero quaternion",
    ),
    code(
        "imp::ros2-input-frame",
        "a pose input's header.frame_id is empty or not a link of the script's robot",
    ),
    code(
        "imp::ros2-bad-joint-state",
        "an incoming joint state is malformed or does not match the model",
    ),
    code(
        "imp::ros2-bad-command",
        "a torque command does not have one entry per bridged joint",
    ),
    code(
        "imp::ros2-bad-torque-command",
        "the robot endpoint cannot decode or apply a torque command",
    ),
    code("imp::ros2-publish", "a command could not be published"),
    code(
        "imp::ros2-watchdog",
        "the bridge's watchdog tripped and held the robot",
    ),
    code(
        "imp::ros2-sim-only-event",
        "a script event (push, release, remove) that only the simulator can perform",
    ),
    code(
        "imp::ros2-sim-only-probe",
        "a probe of the simulator's scene (contact force, cloth tension) in a run on a robot",
    ),
    code(
        "imp::ros2-no-gripper-topic",
        "a grip action without a configured gripper topic",
    ),
    code(
        "imp::ros2-no-gripper-server",
        "a configured gripper action server was not discovered at start-up",
    ),
    code(
        "imp::ros2-gripper-failed",
        "a gripper action goal was rejected, aborted, cancelled or not answered, or could not be sent or read",
    ),
    code(
        "imp::ros2-grip-needs-width",
        "`grip ARM open|close` on an arm whose gripper is a ROS 2 action",
    ),
    // The controller (built from a compiled schedule; these are faults of the library API or of
    // imp itself, since the checker rejects such scripts first).
    code(
        "imp::control::size-mismatch",
        "a gain, reference or state of the wrong size",
    ),
    code(
        "imp::control::bad-value",
        "a gain or limit that is not finite and non-negative",
    ),
    code(
        "imp::control::bad-index",
        "an element, limit or frame index out of range, or chains without one base",
    ),
    code(
        "imp::control::bad-dof",
        "a chain degree of freedom the robot does not have",
    ),
    code(
        "imp::control::too-many-dofs",
        "a nullspace or inertia element on a chain of more than 8 joints",
    ),
    code(
        "imp::control::wrong-params",
        "an element given another kind's parameters",
    ),
    code("imp::control::bad-axis", "an unknown task axis"),
    // The simulator (its errors end the run with a safe stop; bar-misfit and merged-link are
    // run warnings).
    code(
        "imp::sim::io",
        "the simulator cannot read a file (the URDF)",
    ),
    code(
        "imp::sim::bad-urdf",
        "the URDF cannot be built into the simulator",
    ),
    code(
        "imp::sim::unknown-joint",
        "a joint the simulated robot does not have",
    ),
    code(
        "imp::sim::duplicate-joint",
        "a joint named twice in a joint order",
    ),
    code(
        "imp::sim::unknown-frame",
        "a link or frame the simulated robot does not have",
    ),
    code(
        "imp::sim::unknown-object",
        "a scene object the simulator does not have",
    ),
    code(
        "imp::sim::wrong-length",
        "a state or torque vector of the wrong length",
    ),
    code(
        "imp::sim::not-finite",
        "a torque, state or setting that is NaN or infinite",
    ),
    code("imp::sim::bad-config", "an invalid simulator setting"),
    code("imp::sim::diverged", "the simulation diverged"),
    code("imp::sim::no-sensor", "no force/torque sensor at a frame"),
    code(
        "imp::sim::not-a-bar",
        "only a bar can be bolted on during a run",
    ),
    code(
        "imp::sim::bad-bar",
        "a bar joins arms the robot does not have",
    ),
    code(
        "imp::sim::attach",
        "a bar could not be bolted on during the run",
    ),
    code(
        "imp::sim::unknown-arm",
        "an event names an arm the simulator does not have",
    ),
    code(
        "imp::sim::bar-misfit",
        "a bar bolted with the hands off its length (run warning)",
    ),
    code(
        "imp::sim::merged-link",
        "a contact_force link is one rigid body with other links (run warning)",
    ),
];

/// The meaning of non-lint `code`, if it is registered.
pub fn meaning(code: &str) -> Option<&'static str> {
    ALL.iter().find(|c| c.code == code).map(|c| c.meaning)
}
