//! `imp run FILE`: compile a script and drive a robot with it, with a progress bar, a short summary and an optional report folder.

use super::script;
use crate::runtime::record::RecordOptions;
use crate::runtime::run::RunOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which robot to drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// The built-in Rapier simulation.
    Sim,
    /// A torque-controlled robot over ROS 2.
    Ros2,
}

/// Arguments of `imp run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The script to run.
    pub file: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Sim)]
    pub backend: BackendKind,
    /// Write trace.csv, summary.json and plots here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Seed of the simulation (the run is deterministic for a script and seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pace the simulation to the wall clock.
    #[arg(long)]
    pub realtime: bool,
    /// Use this URDF file instead of the script's `urdf(...)` candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// An argument for a `.xacro` robot description, `name:=value` (repeatable; after the robot
    /// block's `xacro_args`).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// Set a script's `param`, in the script's units: `--set table_z=12cm`,
    /// `--set hole=[0.46,0.0]m` (repeatable; a later value of a name wins).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = super::script::parse_set)]
    pub set: Vec<(String, String)>,
    /// Drive a script's `input` on the simulator: `--input go=true@3s`,
    /// `--input target=[0.5,0,0.2]m@1s`, `--input knob=0.8@2s` (repeatable: several for one
    /// name make a sequence; without `@TIME`, from the start).
    #[arg(long = "input", value_name = "NAME=VALUE@TIME")]
    pub input: Vec<String>,
    /// Record every N-th tick in the trace and send it `--live` (default 10), and in the
    /// `--record` file (default 1).
    #[arg(long)]
    pub decimate: Option<usize>,
    /// Also write the run as an MCAP file of ROS 2 messages (/joint_states, /tf, probes, phases,
    /// /robot_description), for Foxglove and `ros2 bag play`.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Serve the run as it happens over the Foxglove WebSocket protocol, on `[ADDR:]PORT`
    /// (alone: 127.0.0.1:8765), with the channels of `--record`. Put it after the script:
    /// `imp run task.imp --live`.
    #[arg(
        long,
        value_name = "[ADDR:]PORT",
        num_args = 0..=1,
        default_missing_value = crate::runtime::live::DEFAULT_ADDR
    )]
    pub live: Option<String>,
    /// Stop after this many seconds of task time.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run the control loop's thread at this SCHED_FIFO priority (1-99), with the process's
    /// memory locked and its stack prefaulted (Linux; needs rtprio or CAP_SYS_NICE).
    #[arg(long, value_name = "N")]
    pub rt_priority: Option<i32>,
    /// Pin the control loop's thread to this CPU (Linux).
    #[arg(long, value_name = "K")]
    pub cpu: Option<usize>,
    /// Control rate in Hz, overriding the script's `rate`.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Simulator: leave out the script's `armature` (the reflected motor inertias, Eqn 4.6).
    #[arg(long)]
    pub no_armature: bool,
    /// Add g(q) from the model to the commanded torques, as the script's `compensate gravity`
    /// does (the simulator then simulates the robot's links under gravity). For any backend.
    #[arg(long)]
    pub compensate_gravity: bool,
    #[command(flatten)]
    pub ros2: Ros2Args,
    /// `--backend ros2`: watchdog timeout, ms without a fresh state before the latched hold
    /// (default: the script's `bridge ros2 { watchdog .. }`, else 20).
    #[arg(long)]
    pub watchdog_ms: Option<f64>,
    /// `--backend ros2`: states that arrived longer ago than this (ms, on this machine's
    /// clock; header stamps may be in any clock) are rejected; 0 disables (default: the
    /// script's `max_state_age`, else 20).
    #[arg(long)]
    pub max_state_age_ms: Option<f64>,
    /// `--backend ros2`: largest distance (rad) between the script's `start` and the first
    /// measured state; farther, the run stops before sending any torque (default: the
    /// script's `start_tolerance`, else 0.1).
    #[arg(long)]
    pub start_tolerance: Option<f64>,
    /// `--backend ros2`: a joint the robot's first state must carry (repeatable), e.g. a
    /// gripper's finger; the run stops before motion when it is absent.
    #[arg(long, value_name = "JOINT")]
    pub require_joint: Vec<String>,
    /// `--backend ros2`: gripper command topic (std_msgs/Float64MultiArray, 0 closed, 1 open),
    /// once per arm in the script's arm order.
    #[arg(long)]
    pub gripper_topic: Vec<String>,
    /// `--backend ros2`: `ARM=TOPIC` of a force/torque sensor (geometry_msgs/WrenchStamped, the
    /// wrench the world exerts on the robot, in the header's frame, a URDF link), repeatable. It
    /// feeds `tip_force` / `tip_torque` and inertia shaping; a silent sensor trips the watchdog.
    /// Replaces the script's `wrench_topic` of the same arm.
    #[arg(long, value_name = "ARM=TOPIC")]
    pub wrench_topic: Vec<String>,
    /// `--backend ros2`: seconds to wait for the robot and its first state.
    #[arg(long, default_value_t = 10.0)]
    pub connect_timeout: f64,
    /// `--backend ros2`: run on simulation time, ROS 2's `use_sim_time` (default: the script's
    /// `clock sim`): `/clock` (rosgraph_msgs/Clock) is the run's clock, for phases, the watchdog
    /// and the state age, and the loop ticks once per new state.
    #[arg(long)]
    pub use_sim_time: bool,
    /// `--backend ros2` on simulation time: the longest wall-clock silence of `/clock`, ms,
    /// before the safe stop (default 500).
    #[arg(long)]
    pub clock_timeout_ms: Option<f64>,
}

/// How torques go out over ROS 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CommandsArg {
    /// std_msgs/Float64MultiArray to ros2_control's forward effort controller.
    Effort,
    /// baxter_core_msgs/JointCommand (TORQUE_MODE) on /robot/limb/<side>/joint_command.
    Baxter,
}

/// The ROS 2 connection, shared by `imp run --backend ros2` and `imp sim-serve`. Each flag
/// given overrides the script's `bridge ros2 { ... }` block.
#[derive(clap::Args, Debug, Clone)]
pub struct Ros2Args {
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    pub domain: Option<u16>,
    /// Bind DDS to 127.0.0.1 only (discovery and data).
    #[arg(long)]
    pub loopback_only: bool,
    /// Command mapping (default: the script's `commands`, else effort).
    #[arg(long, value_enum)]
    pub commands: Option<CommandsArg>,
    /// sensor_msgs/JointState topic (default /joint_states; with `--commands baxter`, Baxter's
    /// own /robot/joint_states).
    #[arg(long)]
    pub state_topic: Option<String>,
    /// Topic of the forward effort controller (`--commands effort`; default
    /// /effort_controller/commands), or `ARM=TOPIC` once per arm for one controller per arm.
    #[arg(long, value_name = "TOPIC|ARM=TOPIC")]
    pub effort_topic: Vec<String>,
    /// The effort command's joint order, the controller's `joints` list (default: the script's
    /// arms' joints in script order; sim-serve without --scene: every joint).
    #[arg(long, value_delimiter = ',', value_name = "JOINT,...")]
    pub effort_joints: Option<Vec<String>>,
    /// DDS Security: an SROS2 keystore (`ros2 security create_keystore`, or openssl as
    /// docs/robots.md shows); only participants with the same CAs and permissions that allow it
    /// then exchange states and commands (default: the script's `keystore`, else
    /// ROS_SECURITY_KEYSTORE when ROS_SECURITY_ENABLE=true, else no security).
    #[arg(long, value_name = "DIR")]
    pub keystore: Option<std::path::PathBuf>,
    /// The keystore's enclave this participant uses, e.g. /imp (its files are in
    /// KEYSTORE/enclaves/imp; default: the script's `enclave`, else
    /// ROS_SECURITY_ENCLAVE_OVERRIDE, else /imp).
    #[arg(long, value_name = "ENCLAVE")]
    pub enclave: Option<String>,
}

#[cfg(feature = "ros2")]
impl Ros2Args {
    /// The backend settings: the script's `bridge ros2` block (`plan`, of the script in
    /// folder `script_dir`, which a relative `keystore` is taken from), then these flags.
    pub fn settings(
        &self,
        plan: Option<&crate::compile::bridge::BridgePlan>,
        script_dir: Option<&std::path::Path>,
    ) -> crate::backends::ros2_backend::Ros2Settings {
        use crate::backends::ros2_backend::{CommandKind, Ros2Settings};
        let mut s = Ros2Settings::default();
        if let Some(plan) = plan {
            s.apply_plan(plan);
            if let (Some(k), Some(dir)) = (&s.keystore, script_dir)
                && k.is_relative()
            {
                s.keystore = Some(dir.join(k));
            }
        }
        if self.keystore.is_some() {
            s.keystore = self.keystore.clone();
        }
        if self.enclave.is_some() {
            s.enclave = self.enclave.clone();
        }
        if self.domain.is_some() {
            s.domain_id = self.domain;
        }
        s.loopback_only |= self.loopback_only;
        if let Some(c) = self.commands {
            s.commands = match c {
                CommandsArg::Effort => CommandKind::Effort,
                CommandsArg::Baxter => CommandKind::Baxter,
            };
            if plan.and_then(|p| p.state_topic.as_ref()).is_none() {
                s.state_topic = match c {
                    CommandsArg::Effort => "/joint_states".into(),
                    CommandsArg::Baxter => "/robot/joint_states".into(),
                };
            }
        }
        if let Some(t) = &self.state_topic {
            s.state_topic = t.clone();
        }
        if !self.effort_topic.is_empty() {
            s.effort_topics = self.effort_topic.clone();
            if self.effort_joints.is_none() && self.effort_topic.iter().any(|t| t.contains('=')) {
                // Per-arm topics from the command line replace a script's single order.
                s.effort_joints = None;
            }
        }
        if let Some(order) = &self.effort_joints {
            s.effort_joints = Some(order.clone());
        }
        s
    }
}

pub fn run(args: &RunArgs) -> ExitCode {
    let mut loaded = match script::load(
        &args.file,
        args.urdf.clone(),
        &args.xacro_arg,
        args.rate,
        &args.set,
        100,
    ) {
        Ok(l) => l,
        Err(code) => return code,
    };
    if args.compensate_gravity {
        loaded.schedule.robot.compensate_gravity = true;
    }
    let inputs = match input_samples(args, &loaded) {
        Ok(s) => s,
        Err(diags) => {
            script::print_diagnostics(&diags, 100);
            return ExitCode::from(1);
        }
    };
    let (record, live) = match record_options(args, &loaded).and_then(|r| {
        let l = live_options(args, &loaded)?;
        Ok((r, l))
    }) {
        Ok(r) => r,
        Err(d) => {
            script::print_diagnostics(&[d], 100);
            return ExitCode::from(1);
        }
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second handler cannot be installed in the same process (tests); the run then simply has no Ctrl-C.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    // SIGTERM (a process manager, `kill`) and SIGHUP (a closed terminal) stop the run the same
    // safe way, so that the robot is not left pushing.
    let signal = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
        let _ = signal_hook::flag::register_usize(sig, signal.clone(), sig as usize);
    }
    let opts = RunOptions {
        report_dir: args.report.clone(),
        decimate: args.decimate.unwrap_or(10).max(1),
        realtime: args.realtime,
        max_time: args.max_time,
        progress: !args.quiet,
        seed: args.seed,
        interrupt,
        signal,
        record,
        live,
        rt: crate::runtime::rt::RtRequest {
            priority: args.rt_priority,
            cpu: args.cpu,
        },
        ..RunOptions::default()
    };
    let result = match args.backend {
        BackendKind::Sim => run_sim(&loaded, &opts, args.no_armature, inputs),
        BackendKind::Ros2 => run_ros2(&loaded, &opts, args),
    };
    match result {
        Ok(summary) => {
            let ratio = if summary.wall_time_s > 0.0 {
                summary.sim_time_s / summary.wall_time_s
            } else {
                f64::INFINITY
            };
            eprintln!(
                "{}: {} ticks, {:.2} s task time in {:.2} s wall time ({ratio:.1}x real time), {} saturation events",
                summary.script,
                summary.ticks,
                summary.sim_time_s,
                summary.wall_time_s,
                summary.safety.saturation_events
            );
            for p in loaded.schedule.params.iter().filter(|p| p.set) {
                eprintln!("  param {}", p.describe());
            }
            for p in &summary.phases {
                let name = match p.pass {
                    Some(k) => format!("{}#{k}", p.name),
                    None => p.name.clone(),
                };
                eprintln!(
                    "  phase {name:<16} {:>8.3} s .. {:>8.3} s",
                    p.start_s, p.end_s
                );
            }
            for (name, ps) in &summary.probes {
                for (phase, st) in &ps.per_phase {
                    eprintln!(
                        "  probe {name:<20} {phase:<16} mean {:>10.4}  min {:>10.4}  max {:>10.4}",
                        st.mean, st.min, st.max
                    );
                }
            }
            for w in &summary.warnings {
                eprintln!("warning: {w}");
            }
            if let Some(dir) = &args.report {
                eprintln!("  report written to {}", dir.display());
            }
            if let Some(r) = &summary.record {
                eprintln!(
                    "  recorded {} ({} messages, {} samples, {} dropped)",
                    r.path, r.messages, r.samples, r.dropped
                );
                if let Some(e) = &r.error {
                    eprintln!(
                        "warning[imp::record-io]: the recording stopped early: {e}; the file is readable up to its last complete chunk"
                    );
                }
            }
            if let Some(f) = &summary.safety.final_stop {
                eprintln!("  final stop: {}", f.description);
            }
            if let Some(l) = &summary.live {
                eprintln!(
                    "  served {} ({} messages, {} samples, {} dropped; {} clients, {} messages dropped for slow clients)",
                    l.path,
                    l.messages,
                    l.samples,
                    l.dropped,
                    l.clients.unwrap_or(0),
                    l.client_dropped.unwrap_or(0)
                );
            }
            if summary.safety.safe_stop {
                eprintln!(
                    "error[imp::safe-stop]: the run stopped safely: {}",
                    summary.safety.reason.as_deref().unwrap_or("unknown reason")
                );
                return ExitCode::from(1);
            }
            if let Some(o) = &summary.outcome
                && o.status == "failed"
            {
                eprintln!(
                    "error[imp::task-failed]: the task failed in {}: {}",
                    failed_in(&summary.phases),
                    o.message.as_deref().unwrap_or("")
                );
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(d) => {
            script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}

/// `--record`: checks that the file can be written before anything starts, and reads the URDF
/// text for `/robot_description`.
fn record_options(
    args: &RunArgs,
    loaded: &script::Loaded,
) -> Result<Option<RecordOptions>, crate::diagnostics::Diagnostic> {
    let Some(path) = &args.record else {
        return Ok(None);
    };
    crate::runtime::record::check_writable(path)?;
    let urdf = Some(loaded.model.urdf_text().clone());
    Ok(Some(RecordOptions {
        path: path.clone(),
        decimate: args.decimate.unwrap_or(1).max(1),
        urdf,
    }))
}

/// The `--input` values, read against the script's inputs; on ROS 2 they come from their
/// topics, so `--input` there is refused.
fn input_samples(
    args: &RunArgs,
    loaded: &script::Loaded,
) -> Result<Vec<crate::check::program::InputSample>, Vec<crate::diagnostics::Diagnostic>> {
    if !args.input.is_empty() && !matches!(args.backend, BackendKind::Sim) {
        return Err(vec![
            crate::diagnostics::Diagnostic::error(
                "imp::bad-option",
                "`--input` drives inputs on the simulator only",
            )
            .with_help("on ROS 2 each input is read from the topic its `input` item names"),
        ]);
    }
    crate::check::resolve::read_input_flags(&loaded.program, &args.input).map_err(|ds| {
        ds.into_iter()
            .map(|d| d.with_source(loaded.source.clone()))
            .collect()
    })
}

/// `--live`: starts the server before anything runs, so that a port in use is an error
/// before the first tick.
fn live_options(
    args: &RunArgs,
    loaded: &script::Loaded,
) -> Result<Option<crate::runtime::live::LiveOptions>, crate::diagnostics::Diagnostic> {
    use crate::runtime::live::{LiveOptions, LiveServer, mesh_base, parse_addr};
    let Some(text) = &args.live else {
        return Ok(None);
    };
    let addr = parse_addr(text)?;
    let server = LiveServer::start(addr, mesh_base(&loaded.urdf_path))?;
    eprintln!(
        "serving the run on {} (Foxglove: Open connection, Foxglove WebSocket)",
        server.url()
    );
    Ok(Some(LiveOptions {
        server: Arc::new(server),
        // The trace's rows: a viewer draws at tens of hertz, and every tick of a 1 kHz loop
        // would cost the run a third of its speed on a 2-core machine (docs/measurements.md).
        decimate: args.decimate.unwrap_or(10).max(1),
        urdf: Some(loaded.model.urdf_text().clone()),
    }))
}

#[cfg(feature = "sim")]
fn run_sim(
    loaded: &script::Loaded,
    opts: &RunOptions,
    no_armature: bool,
    inputs: Vec<crate::check::program::InputSample>,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    use crate::backends::sim_backend::{SimBackend, sim_config};
    let config = sim_config(&loaded.schedule, opts.seed, no_armature);
    let mut backend =
        SimBackend::from_model(&loaded.model, &loaded.urdf_path, config)?.with_inputs(inputs);
    crate::runtime::run::run(&loaded.schedule, &loaded.model, &mut backend, opts)
}

#[cfg(not(feature = "sim"))]
fn run_sim(
    _: &script::Loaded,
    _: &RunOptions,
    _: bool,
    _: Vec<crate::check::program::InputSample>,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    Err(crate::diagnostics::Diagnostic::error(
        "imp::backend-unavailable",
        "this `imp` was built without the simulator",
    )
    .with_help("rebuild with `--features sim`"))
}

#[cfg(feature = "ros2")]
pub(crate) fn bad_flag(flag: &str, v: f64, want: &str) -> crate::diagnostics::Diagnostic {
    crate::diagnostics::Diagnostic::error(
        "imp::bad-option",
        format!("{flag} is {v}, but it must be {want}"),
    )
}

#[cfg(feature = "ros2")]
fn run_ros2(
    loaded: &script::Loaded,
    opts: &RunOptions,
    args: &RunArgs,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    use crate::backends::ros2_backend::Ros2Backend;
    use std::time::Duration;
    let ms = |flag: &str, v: f64, zero_ok: bool| {
        if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) && v < 3.6e6 {
            Ok(Duration::from_secs_f64(v / 1e3))
        } else {
            Err(bad_flag(flag, v, "a positive number of milliseconds")
                .with_help("e.g. --watchdog-ms 20 for a 1 kHz loop"))
        }
    };
    let mut settings = args
        .ros2
        .settings(loaded.schedule.robot.bridge.as_ref(), args.file.parent());
    if let Some(v) = args.watchdog_ms {
        settings.watchdog = ms("--watchdog-ms", v, false)?;
    }
    if let Some(v) = args.max_state_age_ms {
        let age = ms("--max-state-age-ms", v, true)?;
        settings.max_state_age = (!age.is_zero()).then_some(age);
    }
    settings.sim_time |= args.use_sim_time;
    if let Some(v) = args.clock_timeout_ms {
        settings.clock_timeout = ms("--clock-timeout-ms", v, false)?;
    }
    let wait = args.connect_timeout;
    if !(wait.is_finite() && wait > 0.0 && wait < 3.6e3) {
        return Err(bad_flag(
            "--connect-timeout",
            wait,
            "a positive number of seconds",
        ));
    }
    settings.connect_timeout = Duration::from_secs_f64(wait);
    if let Some(tol) = args.start_tolerance {
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(bad_flag(
                "--start-tolerance",
                tol,
                "a non-negative number of radians",
            ));
        }
        settings.start_tolerance = tol;
    }
    for j in &args.require_joint {
        if !settings.require_joints.contains(j) {
            settings.require_joints.push(j.clone());
        }
    }
    settings.gripper_topics = args.gripper_topic.clone();
    for item in &args.wrench_topic {
        match item.split_once('=') {
            Some((arm, topic)) => settings.set_wrench_topic(arm.trim(), topic.trim()),
            // No arm: left for the backend to report.
            None => settings.wrench_topics.push(item.clone()),
        }
    }
    settings.hold_damping = opts.hold_damping;
    // Said before anything moves: a condition on such a probe never holds on a robot.
    super::script::print_diagnostics(
        &crate::runtime::backend::sim_only_probe_warnings(&loaded.schedule),
        100,
    );
    let mut backend = Ros2Backend::new(settings).with_model(loaded.model.clone());
    // The run ends with the bridge's final stop, whatever ended it (the loop catches a panic
    // in a tick); `finish` here only covers a run that failed before its loop.
    let result = crate::runtime::run::run(&loaded.schedule, &loaded.model, &mut backend, opts);
    if let Some(f) = backend.finish() {
        eprintln!("  final stop: {}", f.description);
    }
    if let Some(b) = backend.bridge() {
        for line in b.stats().summary_lines() {
            eprintln!("  bridge: {line}");
        }
        if let Some(dir) = &opts.report_dir {
            let json = serde_json::to_string_pretty(&backend.stats_json()).unwrap_or_default();
            if let Err(e) = std::fs::write(dir.join("bridge.json"), json) {
                eprintln!("warning: cannot write bridge.json: {e}");
            }
        }
    }
    result
}

#[cfg(not(feature = "ros2"))]
fn run_ros2(
    _: &script::Loaded,
    _: &RunOptions,
    _: &RunArgs,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    Err(crate::diagnostics::Diagnostic::error(
        "imp::backend-unavailable",
        "this `imp` was built without the ROS 2 bridge",
    )
    .with_help("rebuild with `--features ros2`"))
}

#[cfg(all(test, feature = "ros2"))]
mod tests {
    use super::*;
    use crate::backends::ros2_backend::CommandKind;
    use crate::compile::bridge::BridgePlan;
    use std::time::Duration;

    fn flags() -> Ros2Args {
        Ros2Args {
            domain: None,
            loopback_only: false,
            commands: None,
            state_topic: None,
            effort_topic: Vec::new(),
            effort_joints: None,
            keystore: None,
            enclave: None,
        }
    }

    #[test]
    fn issue_13_flags_override_the_bridge_block() {
        let plan = BridgePlan {
            domain: Some(7),
            state_topic: Some("/panda/joint_states".into()),
            effort_topics: vec![(None, "/panda/commands".into())],
            effort_joints: Some(vec!["b".into(), "a".into()]),
            watchdog: Some(Duration::from_millis(100)),
            ..BridgePlan::default()
        };
        // No flags: the block.
        let s = flags().settings(Some(&plan), None);
        assert_eq!(s.domain_id, Some(7));
        assert_eq!(s.state_topic, "/panda/joint_states");
        assert_eq!(s.effort_topics, ["/panda/commands"]);
        assert_eq!(s.effort_joints, Some(vec!["b".into(), "a".into()]));
        assert_eq!(s.watchdog, Duration::from_millis(100));
        // Flags win, each for its own setting.
        let f = Ros2Args {
            domain: Some(3),
            state_topic: Some("/joint_states".into()),
            effort_topic: vec!["hand=/hand/commands".into()],
            ..flags()
        };
        let s = f.settings(Some(&plan), None);
        assert_eq!(s.domain_id, Some(3));
        assert_eq!(s.state_topic, "/joint_states");
        assert_eq!(s.effort_topics, ["hand=/hand/commands"]);
        assert_eq!(
            s.effort_joints, None,
            "per-arm topics drop the block's single order"
        );
        assert_eq!(s.watchdog, Duration::from_millis(100));
        // `--commands baxter` takes Baxter's state topic unless the block names one.
        let baxter = Ros2Args {
            commands: Some(CommandsArg::Baxter),
            ..flags()
        };
        assert_eq!(
            baxter.settings(None, None).state_topic,
            "/robot/joint_states"
        );
        assert_eq!(baxter.settings(None, None).commands, CommandKind::Baxter);
        assert_eq!(
            baxter.settings(Some(&plan), None).state_topic,
            "/panda/joint_states"
        );
        // A relative keystore in the block is the script's folder's; a flag's is taken as given.
        let secured = BridgePlan {
            keystore: Some("ks".into()),
            enclave: Some("/robot".into()),
            ..BridgePlan::default()
        };
        let dir = std::path::Path::new("/tasks");
        let s = flags().settings(Some(&secured), Some(dir));
        assert_eq!(s.keystore, Some(dir.join("ks")));
        assert_eq!(s.enclave.as_deref(), Some("/robot"));
        let f = Ros2Args {
            keystore: Some("other".into()),
            enclave: Some("/imp".into()),
            ..flags()
        };
        let s = f.settings(Some(&secured), Some(dir));
        assert_eq!(s.keystore, Some("other".into()));
        assert_eq!(s.enclave.as_deref(), Some("/imp"));
        // Without a block, the defaults.
        let s = flags().settings(None, None);
        assert_eq!(s.domain_id, None);
        assert_eq!(s.state_topic, "/joint_states");
        assert!(s.effort_topics.is_empty());
    }
}

/// Where a task failed: `phase `NAME``, or in a parallel block the phases of the branches that
/// ended with it (`phases `press` (branch `contact`), `wait` (branch `watchdog`)`).
fn failed_in(phases: &[crate::runtime::summary::PhaseSpan]) -> String {
    let Some(last) = phases.last() else {
        return "phase ``".to_string();
    };
    if last.branch.is_none() {
        return format!("phase `{}`", last.name);
    }
    let with: Vec<String> = phases
        .iter()
        .filter(|p| p.branch.is_some() && p.end_s == last.end_s && p.ended_by.is_some())
        .map(|p| {
            format!(
                "`{}` (branch `{}`)",
                p.name,
                p.branch.as_deref().unwrap_or("")
            )
        })
        .collect();
    format!("phases {}", with.join(", "))
}
