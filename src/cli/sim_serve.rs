//! `imp sim-serve`: the Rapier simulator served as a ROS 2 robot, publishing joint states at a
//! fixed rate and applying the torque commands it receives, in real time. This file parses the
//! flags, loads the scene script and prints; `backends::sim_serve` serves.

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
    /// Set a param of the `--scene` script, in its units: `--set table_z=12cm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = super::script::parse_set, requires = "scene")]
    pub set: Vec<(String, String)>,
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
fn serve(args: &SimServeArgs) -> Result<(), crate::diagnostics::Diagnostic> {
    use crate::backends::sim_serve::{ServeOptions, SimServer};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    check_flags(args)?;
    let (scene, urdf, model) = load_robot(args)?;
    let settings = args.ros2.settings(
        scene
            .as_ref()
            .and_then(|l| l.schedule.robot.bridge.as_ref()),
        args.scene.as_deref().and_then(std::path::Path::parent),
    );
    let options = ServeOptions {
        rate: args.rate,
        duration: args.duration,
        hold_until_command: args.hold_until_command,
        initial_q: args.initial_q.clone(),
    };
    let mut server = SimServer::new(scene.as_ref(), &urdf, &model, settings, options)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let flag = stop.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    eprintln!("imp sim-serve: {}; Ctrl-C stops", server.description());
    let fault = server.serve(&stop, &mut |d| {
        eprintln!("warning: a torque command was rejected (the robot keeps the previous torque):");
        super::script::print_diagnostics(&[d], 100);
    });
    write_stats(args, &server.stats())?;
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
    use crate::backends::sim_serve::{KnownRobot, resolve_known_robot};
    use crate::diagnostics::Diagnostic;
    let scene = match &args.scene {
        Some(path) => Some(
            super::script::load(path, args.urdf.clone(), &[], None, &args.set, 100).map_err(
                |_| {
                    Diagnostic::error(
                        "imp::bad-scene",
                        format!(
                            "the scene script `{}` did not load (see above)",
                            path.display()
                        ),
                    )
                },
            )?,
        ),
        None => None,
    };
    let (urdf, model) = match scene {
        Some(ref l) => (l.urdf_path.clone(), l.model.clone()),
        None => {
            let urdf = match (&args.urdf, args.robot) {
                (Some(p), _) => p.clone(),
                (None, Some(RobotArg::Baxter)) => resolve_known_robot(KnownRobot::Baxter)?,
                (None, None) => {
                    return Err(Diagnostic::error(
                        "imp::bad-option",
                        "`imp sim-serve` needs a robot",
                    )
                    .with_help("pass --urdf FILE or --robot baxter"));
                }
            };
            let model = crate::model::Model::from_urdf_file(&urdf)?;
            (urdf, model)
        }
    };
    Ok((scene, urdf, model))
}

/// Prints the serving statistics and writes them to `--stats` when given.
#[cfg(all(feature = "sim", feature = "ros2"))]
fn write_stats(
    args: &SimServeArgs,
    stats: &serde_json::Value,
) -> Result<(), crate::diagnostics::Diagnostic> {
    eprintln!("imp sim-serve: {stats}");
    if let Some(path) = &args.stats {
        std::fs::write(
            path,
            serde_json::to_string_pretty(stats).unwrap_or_default(),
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
