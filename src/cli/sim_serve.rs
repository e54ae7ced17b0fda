//! `imp sim-serve`: the Rapier simulator served as a ROS 2 robot, publishing joint states at a fixed rate and applying the torque commands it receives, in real time.

use super::run::Ros2Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `imp sim-serve`.
#[derive(clap::Args, Debug)]
pub struct SimServeArgs {
    /// The robot's URDF file.
    #[arg(long, conflicts_with = "robot")]
    pub urdf: Option<PathBuf>,
    /// A known robot, found through ROS_PACKAGE_PATH / AMENT_PREFIX_PATH.
    #[arg(long, value_enum)]
    pub robot: Option<RobotArg>,
    /// Serve this script's robot (or --urdf) with its scene objects (tables, shoe, cloth, bar).
    /// Grippers and scripted disturbances are not served.
    #[arg(long, conflicts_with = "robot")]
    pub scene: Option<PathBuf>,
    /// States published (and simulator steps) per second.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    #[command(flatten)]
    pub ros2: Ros2Args,
    /// Start configuration, `JOINT=RAD`, repeatable (other joints start at 0; with none given,
    /// a `--scene` script's `start` is used, as with `imp run --backend sim`).
    #[arg(long = "initial-q", value_name = "JOINT=RAD")]
    pub initial_q: Vec<String>,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Hold the robot still (the simulation does not step) until the first torque command
    /// arrives, as a robot whose brakes hold it before a controller takes over. Without it a
    /// scene under gravity falls while the controller connects.
    #[arg(long)]
    pub hold_until_command: bool,
    /// Write counters (states published, commands applied, overruns) as JSON here on exit.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

/// Robots `--robot` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotArg {
    Baxter,
}

pub fn run(args: &SimServeArgs) -> ExitCode {
    match serve(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(d) => {
            super::script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}

#[cfg(not(all(feature = "sim", feature = "ros2")))]
fn serve(_: &SimServeArgs) -> Result<(), crate::diagnostics::Diagnostic> {
    Err(crate::diagnostics::Diagnostic::error(
        "imp::backend-unavailable",
        "`imp sim-serve` needs both the simulator and the ROS 2 bridge",
    )
    .with_help("rebuild with `--features sim,ros2`"))
}

#[cfg(all(feature = "sim", feature = "ros2"))]
fn resolve_robot(args: &SimServeArgs) -> Result<PathBuf, crate::diagnostics::Diagnostic> {
    use crate::diagnostics::Diagnostic;
    use crate::model::resolve::PackagePath;
    if let Some(p) = &args.urdf {
        return Ok(p.clone());
    }
    let uris: &[&str] = match args.robot {
        Some(RobotArg::Baxter) => &[
            "package://baxter_description/urdf/baxter.urdf",
            "package://hpp-baxter/urdf/baxter.urdf",
        ],
        None => {
            return Err(
                Diagnostic::error("imp::bad-option", "`imp sim-serve` needs a robot")
                    .with_help("pass --urdf FILE or --robot baxter"),
            );
        }
    };
    let path = PackagePath::from_env();
    let mut last = None;
    for uri in uris {
        match path.resolve(uri, None) {
            Ok(p) => return Ok(p),
            Err(e) => last = Some(e),
        }
    }
    let help = last.map_or_else(String::new, |e| e.help());
    Err(Diagnostic::error(
        "imp::model-not-found",
        format!("no Baxter URDF found (tried {})", uris.join(", ")),
    )
    .with_help(help))
}

/// Parses `JOINT=RAD` items into `q` (order of `joints`).
#[cfg(all(feature = "sim", feature = "ros2"))]
pub fn calc_initial_q(
    items: &[String],
    joints: &[String],
    q: &mut [f64],
) -> Result<(), crate::diagnostics::Diagnostic> {
    use crate::diagnostics::Diagnostic;
    for item in items {
        let bad = |msg: String| {
            Diagnostic::error("imp::bad-option", msg)
                .with_help("write --initial-q JOINT=RAD, e.g. --initial-q left_e1=1.2")
        };
        let Some((name, value)) = item.split_once('=') else {
            return Err(bad(format!("`{item}` is not JOINT=RAD")));
        };
        let Some(i) = joints.iter().position(|j| j == name.trim()) else {
            return Err(bad(format!(
                "`{}` is not a joint of the robot (it has {})",
                name.trim(),
                joints.join(", ")
            )));
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => q[i] = v,
            _ => {
                return Err(bad(format!(
                    "`{}` is not a finite angle in rad",
                    value.trim()
                )));
            }
        }
    }
    Ok(())
}

#[cfg(all(feature = "sim", feature = "ros2"))]
fn serve(args: &SimServeArgs) -> Result<(), crate::diagnostics::Diagnostic> {
    use crate::backends::ros2::RobotEndpoint;
    use crate::backends::sim::SimConfig;
    use crate::backends::sim_backend::SimBackend;
    use crate::runtime::backend::Backend;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::{Duration, Instant};

    check_flags(args)?;
    let (scene, urdf, model) = load_robot(args)?;
    let joints: Vec<String> = model.dof_names().to_vec();
    let n = joints.len();
    let dt = 1.0 / args.rate;
    // A scene script brings its robot block: armature, gravity on the links, start.
    let config = match &scene {
        Some(l) => SimConfig {
            dt,
            ..crate::backends::sim_backend::sim_config(&l.schedule, 0, false)
        },
        None => SimConfig {
            dt,
            ..SimConfig::default()
        },
    };
    let mut q = match (&scene, args.initial_q.is_empty()) {
        (Some(l), true) => l
            .schedule
            .robot
            .start_q
            .clone()
            .unwrap_or_else(|| vec![0.0; n]),
        _ => vec![0.0; n],
    };
    calc_initial_q(&args.initial_q, &joints, &mut q)?;
    let mut qd = vec![0.0; n];
    let mut sim = SimBackend::from_model(&model, &urdf, config)?.with_initial_q(q.clone());
    // Sets the joint order and start state (and builds the scene around the robot). Joints the
    // simulator holds still (such as hpp-baxter's fingers) are published at zero.
    match &scene {
        Some(l) => sim.bind(&joints, &l.schedule)?,
        None => sim.bind_joints(&joints)?,
    }

    let mut settings = args.ros2.settings(
        scene
            .as_ref()
            .and_then(|l| l.schedule.robot.bridge.as_ref()),
        args.scene.as_deref().and_then(std::path::Path::parent),
    );
    settings.node_name = "imp_sim_serve".into();
    let period = Duration::from_secs_f64(dt);
    // The commands the robot takes: the script's arms' joints (as `imp run` sends them), or
    // `--effort-joints` (the controller's `joints`), or every joint without a script.
    let driven = match &scene {
        Some(l) => crate::backends::ros2::Driven::of_schedule(&l.schedule, &joints),
        None => crate::backends::ros2::Driven::all(&joints),
    };
    let driven = match &settings.effort_joints {
        Some(order) if scene.is_none() => crate::backends::ros2::Driven {
            names: order.clone(),
            dofs: Vec::new(),
            arms: Vec::new(),
        },
        _ => driven,
    };
    let robot_config = settings.robot_config(&joints, &driven, period)?;
    let mut robot = RobotEndpoint::new(&robot_config)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let flag = stop.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    eprintln!(
        "imp sim-serve: {} joints of {} on `{}` at {} Hz, commands {:?} on {}; Ctrl-C stops",
        n,
        urdf.display(),
        settings.state_topic,
        args.rate,
        settings.commands,
        robot_config
            .commands
            .topics()
            .iter()
            .map(|(t, j)| format!("`{t}` [{}]", j.join(", ")))
            .collect::<Vec<_>>()
            .join(" and ")
    );
    let started = Instant::now();
    let mut counters = Counters::default();
    let fault = serve_loop(
        args,
        &mut sim,
        &mut robot,
        &stop,
        (&mut q, &mut qd),
        started,
        &mut counters,
    );
    write_stats(args, &counters, sim.time(), started, &robot)?;
    match fault {
        Some(d) => Err(d),
        None => Ok(()),
    }
}

/// `--rate` and `--duration` are in range.
#[cfg(all(feature = "sim", feature = "ros2"))]
fn check_flags(args: &SimServeArgs) -> Result<(), crate::diagnostics::Diagnostic> {
    if !(args.rate.is_finite() && (1.0..=10_000.0).contains(&args.rate)) {
        return Err(super::run::bad_flag(
            "--rate",
            args.rate,
            "between 1 and 10000 Hz",
        ));
    }
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(super::run::bad_flag(
            "--duration",
            d,
            "a positive number of seconds",
        ));
    }
    Ok(())
}

/// The served robot: with a scene, the script's robot (or --urdf) and its scene objects;
/// without, the robot of `--urdf` or `--robot`.
#[cfg(all(feature = "sim", feature = "ros2"))]
fn load_robot(
    args: &SimServeArgs,
) -> Result<
    (Option<super::script::Loaded>, PathBuf, crate::model::Model),
    crate::diagnostics::Diagnostic,
> {
    let scene = match &args.scene {
        Some(path) => Some(
            super::script::load(path, args.urdf.clone(), &[], None, 100).map_err(|_| {
                crate::diagnostics::Diagnostic::error(
                    "imp::bad-scene",
                    format!(
                        "the scene script `{}` did not load (see above)",
                        path.display()
                    ),
                )
            })?,
        ),
        None => None,
    };
    let (urdf, model) = match scene {
        Some(ref l) => (l.urdf_path.clone(), l.model.clone()),
        None => {
            let urdf = resolve_robot(args)?;
            let model = crate::model::Model::from_urdf_file(&urdf)?;
            (urdf, model)
        }
    };
    Ok((scene, urdf, model))
}

/// What the serving loop counts.
#[cfg(all(feature = "sim", feature = "ros2"))]
#[derive(Default)]
struct Counters {
    num_steps: u64,
    num_states: u64,
    num_overruns: u64,
    num_slipped_steps: u64,
    num_bad_commands: u64,
}

/// Steps the simulator on the wall clock with the latest torque command and publishes its
/// state, until Ctrl-C, `--duration` or a fault (returned).
#[cfg(all(feature = "sim", feature = "ros2"))]
fn serve_loop(
    args: &SimServeArgs,
    sim: &mut crate::backends::sim_backend::SimBackend,
    robot: &mut crate::backends::ros2::RobotEndpoint,
    stop: &std::sync::atomic::AtomicBool,
    (q, qd): (&mut [f64], &mut [f64]),
    started: std::time::Instant,
    c: &mut Counters,
) -> Option<crate::diagnostics::Diagnostic> {
    use crate::backends::ros2::msg::Time;
    use crate::runtime::backend::Backend;
    use std::sync::atomic::Ordering;
    use std::time::{Duration, Instant};
    /// Steps taken at most in one iteration to catch up with the wall clock; beyond that the
    /// simulation slips (time is dropped) rather than running a long burst on stale torques.
    const MAX_CATCH_UP: u64 = 20;
    let dt = 1.0 / args.rate;
    let mut tau = vec![0.0; q.len()];
    let fault = |f: crate::runtime::backend::BackendFault| {
        Some(crate::diagnostics::Diagnostic::error(f.code, f.message))
    };
    let mut origin = started;
    while !stop.load(Ordering::Relaxed) {
        if args
            .duration
            .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
        {
            break;
        }
        if let Err(d) = robot.take_commands() {
            c.num_bad_commands += 1;
            if c.num_bad_commands == 1 {
                eprintln!(
                    "warning: a torque command was rejected (the robot keeps the previous torque):"
                );
                super::script::print_diagnostics(&[d], 100);
            }
        }
        tau.copy_from_slice(robot.torque());
        if args.hold_until_command && robot.num_commands() == 0 {
            // Braked: publish the state at rest without stepping, on the wall-clock grid.
            origin = Instant::now() - Duration::from_secs_f64(c.num_steps as f64 * dt);
            if let Err(d) = robot.publish_state(Time::now(), q, qd, &tau) {
                return Some(d);
            }
            c.num_states += 1;
            std::thread::sleep(Duration::from_secs_f64(dt));
            continue;
        }
        if let Err(f) = sim.write_torques(&tau) {
            return fault(f);
        }
        let due = ((origin.elapsed().as_secs_f64() / dt) as u64).max(c.num_steps + 1);
        let mut k = due - c.num_steps;
        if k > 1 {
            c.num_overruns += 1;
        }
        if k > MAX_CATCH_UP {
            let slip = k - MAX_CATCH_UP;
            c.num_slipped_steps += slip;
            origin += Duration::from_secs_f64(slip as f64 * dt);
            k = MAX_CATCH_UP;
        }
        for _ in 0..k {
            if let Err(f) = sim.advance() {
                return fault(f);
            }
        }
        c.num_steps += k;
        if let Err(f) = sim.read_state(q, qd) {
            return fault(f);
        }
        match robot.publish_state(Time::now(), q, qd, &tau) {
            Ok(true) => c.num_states += 1,
            Ok(false) => {}
            Err(d) => return Some(d),
        }
        let next = origin + Duration::from_secs_f64(c.num_steps as f64 * dt);
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
    }
    None
}

/// Prints the serving statistics and writes them to `--stats` when given.
#[cfg(all(feature = "sim", feature = "ros2"))]
fn write_stats(
    args: &SimServeArgs,
    c: &Counters,
    sim_time_s: f64,
    started: std::time::Instant,
    robot: &crate::backends::ros2::RobotEndpoint,
) -> Result<(), crate::diagnostics::Diagnostic> {
    let stats = serde_json::json!({
        "num_steps": c.num_steps,
        "sim_time_s": sim_time_s,
        "wall_time_s": started.elapsed().as_secs_f64(),
        "num_states_published": c.num_states,
        "num_state_would_block": robot.num_state_would_block(),
        "num_commands": robot.num_commands(),
        "num_bad_commands": c.num_bad_commands,
        "num_overruns": c.num_overruns,
        "num_slipped_steps": c.num_slipped_steps,
    });
    eprintln!("imp sim-serve: {stats}");
    if let Some(path) = &args.stats {
        std::fs::write(
            path,
            serde_json::to_string_pretty(&stats).unwrap_or_default(),
        )
        .map_err(|e| {
            crate::diagnostics::Diagnostic::error(
                "imp::report-io",
                format!("cannot write `{}`: {e}", path.display()),
            )
        })?;
    }
    Ok(())
}
