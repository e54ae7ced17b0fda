//! The Rapier simulator served as a ROS 2 robot (`imp sim-serve`): the served robot and its
//! scene, its start configuration and joint selection, and the real-time loop that publishes
//! joint states at a fixed rate and applies the torque commands it receives.
//!
//! The CLI parses the flags, loads a scene script, prints and picks the exit code; everything
//! else is here.

use crate::backends::ros2::msg::Time;
use crate::backends::ros2::{Driven, RobotEndpoint};
use crate::backends::ros2_backend::Ros2Settings;
use crate::backends::sim::SimConfig;
use crate::backends::sim_backend::{SimBackend, sim_config};
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::model::resolve::PackagePath;
use crate::pipeline::Loaded;
use crate::runtime::backend::{Backend, BackendFault};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Robots that can be served by name, found through ROS_PACKAGE_PATH / AMENT_PREFIX_PATH.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnownRobot {
    Baxter,
}

/// The URDF of a known robot: the first of its package URIs that resolves.
pub fn resolve_known_robot(robot: KnownRobot) -> Result<PathBuf, Diagnostic> {
    let uris: &[&str] = match robot {
        KnownRobot::Baxter => &[
            "package://baxter_description/urdf/baxter.urdf",
            "package://hpp-baxter/urdf/baxter.urdf",
        ],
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
pub fn calc_initial_q(
    items: &[String],
    joints: &[String],
    q: &mut [f64],
) -> Result<(), Diagnostic> {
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

/// How the robot is served.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// States published (and simulator steps) per second.
    pub rate: f64,
    /// Stop after this many seconds (`None`: until stopped).
    pub duration: Option<f64>,
    /// Hold the robot still until the first torque command arrives.
    pub hold_until_command: bool,
    /// Start configuration, `JOINT=RAD` items (see [`calc_initial_q`]).
    pub initial_q: Vec<String>,
}

/// What the serving loop counts.
#[derive(Clone, Copy, Debug, Default)]
struct Counters {
    num_steps: u64,
    num_states: u64,
    num_overruns: u64,
    num_slipped_steps: u64,
    num_bad_commands: u64,
}

/// The simulator bound to a ROS 2 robot endpoint.
pub struct SimServer {
    sim: SimBackend,
    robot: RobotEndpoint,
    options: ServeOptions,
    q: Vec<f64>,
    qd: Vec<f64>,
    counters: Counters,
    started: Instant,
    description: String,
}

impl SimServer {
    /// Builds the served robot of `model` (read from `urdf`): with a `scene` script, its robot
    /// block (armature, gravity on the links, `start`), its scene objects and its arms' joints
    /// as the driven ones; without, every joint (or `settings.effort_joints`). Joints the
    /// simulator holds still (such as hpp-baxter's fingers) are published at zero.
    pub fn new(
        scene: Option<&Loaded>,
        urdf: &Path,
        model: &Model,
        mut settings: Ros2Settings,
        options: ServeOptions,
    ) -> Result<SimServer, Diagnostic> {
        let joints: Vec<String> = model.dof_names().to_vec();
        let n = joints.len();
        let dt = 1.0 / options.rate;
        let config = match scene {
            Some(l) => SimConfig {
                dt,
                ..sim_config(&l.schedule, 0, false)
            },
            None => SimConfig {
                dt,
                ..SimConfig::default()
            },
        };
        let mut q = match (scene, options.initial_q.is_empty()) {
            (Some(l), true) => l
                .schedule
                .robot
                .start_q
                .clone()
                .unwrap_or_else(|| vec![0.0; n]),
            _ => vec![0.0; n],
        };
        calc_initial_q(&options.initial_q, &joints, &mut q)?;
        let mut sim = SimBackend::from_model(model, urdf, config)?.with_initial_q(q.clone());
        // Sets the joint order and start state (and builds the scene around the robot).
        match scene {
            Some(l) => sim.bind(&joints, &l.schedule)?,
            None => sim.bind_joints(&joints)?,
        }
        settings.node_name = "imp_sim_serve".into();
        // The commands the robot takes: the script's arms' joints (as `imp run` sends them),
        // or `effort_joints` (the controller's `joints`), or every joint without a script.
        let driven = match scene {
            Some(l) => Driven::of_schedule(&l.schedule, &joints),
            None => Driven::all(&joints),
        };
        let driven = match &settings.effort_joints {
            Some(order) if scene.is_none() => Driven {
                names: order.clone(),
                dofs: Vec::new(),
                arms: Vec::new(),
            },
            _ => driven,
        };
        let robot_config = settings.robot_config(&joints, &driven, Duration::from_secs_f64(dt))?;
        let robot = RobotEndpoint::new(&robot_config)?;
        let description = format!(
            "{} joints of {} on `{}` at {} Hz, commands {:?} on {}",
            n,
            urdf.display(),
            settings.state_topic,
            options.rate,
            settings.commands,
            robot_config
                .commands
                .topics()
                .iter()
                .map(|(t, j)| format!("`{t}` [{}]", j.join(", ")))
                .collect::<Vec<_>>()
                .join(" and ")
        );
        Ok(SimServer {
            sim,
            robot,
            options,
            qd: vec![0.0; n],
            q,
            counters: Counters::default(),
            started: Instant::now(),
            description,
        })
    }

    /// What is served, where and how fast, in one line.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Steps the simulator on the wall clock with the latest torque command and publishes its
    /// state, until `stop` is set, the duration is over or a fault (returned). The first
    /// rejected torque command goes to `on_rejected` (the robot keeps the previous torque).
    pub fn serve(
        &mut self,
        stop: &AtomicBool,
        on_rejected: &mut dyn FnMut(Diagnostic),
    ) -> Option<Diagnostic> {
        /// Steps taken at most in one iteration to catch up with the wall clock; beyond that
        /// the simulation slips (time is dropped) rather than running a long burst on stale
        /// torques.
        const MAX_CATCH_UP: u64 = 20;
        let dt = 1.0 / self.options.rate;
        let (sim, robot, c) = (&mut self.sim, &mut self.robot, &mut self.counters);
        let (q, qd) = (&mut self.q, &mut self.qd);
        let mut tau = vec![0.0; q.len()];
        let fault = |f: BackendFault| Some(Diagnostic::error(f.code, f.message));
        self.started = Instant::now();
        let started = self.started;
        let mut origin = started;
        while !stop.load(Ordering::Relaxed) {
            if self
                .options
                .duration
                .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
            {
                break;
            }
            if let Err(d) = robot.take_commands() {
                c.num_bad_commands += 1;
                if c.num_bad_commands == 1 {
                    on_rejected(d);
                }
            }
            tau.copy_from_slice(robot.torque());
            if self.options.hold_until_command && robot.num_commands() == 0 {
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

    /// The serving statistics: steps, simulated and wall time since [`SimServer::serve`]
    /// started, states published, commands applied and rejected, overruns and slipped steps.
    pub fn stats(&self) -> serde_json::Value {
        let c = &self.counters;
        serde_json::json!({
            "num_steps": c.num_steps,
            "sim_time_s": self.sim.time(),
            "wall_time_s": self.started.elapsed().as_secs_f64(),
            "num_states_published": c.num_states,
            "num_state_would_block": self.robot.num_state_would_block(),
            "num_commands": self.robot.num_commands(),
            "num_bad_commands": c.num_bad_commands,
            "num_overruns": c.num_overruns,
            "num_slipped_steps": c.num_slipped_steps,
        })
    }
}
