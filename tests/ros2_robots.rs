//! Issue 13, the bridge against robots that are not its own, end to end over real DDS in a
//! network namespace: a robot far from the script's `start` gets no torque; a robot that does
//! not cancel gravity does not fall when imp stops; a second robot or a second commander on the
//! domain stops the run.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

use imp::backends::ros2::bridge::{create_context, create_node, create_subscription};
use imp::backends::ros2::msg::JointState;
use ros2_support::{
    reexec_in_netns, signal, stderr_of, stop_with_sigint, wait_bounded, wait_until,
};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The Panda's ready pose (franka_ros).
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
const PANDA_JOINTS: &str =
    "panda_joint1,panda_joint2,panda_joint3,panda_joint4,panda_joint5,panda_joint6,panda_joint7";
const BAXTER_LEFT: &str = "left_s0,left_s1,left_e0,left_e1,left_w0,left_w1,left_w2";
const STEP: &str = "tests/fixtures/ros2_step.imp";

/// The simulated robots of this file run one at a time: a 1 kHz `imp sim-serve` beside a 1 kHz
/// imp loop is a core's work, and two pairs on a 2-core machine miss ticks (the safe-stop test
/// then sees a quarter of the commands arrive), which measures the machine, not imp.
fn one_robot_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock().unwrap_or_else(|e| e.into_inner())
}
/// As in tests/ros2_e2e.rs: survives a descheduled process on this shared machine.
const WATCHDOG_MS: &str = "150";

fn root() -> PathBuf {
    robots::crate_dir()
}

fn imp() -> Command {
    robots::imp_command()
}

fn tmp(name: &str) -> PathBuf {
    robots::fresh_dir("ros2-robots", name)
}

/// A Panda holding its ready pose (its `start`) for `seconds`, with or without `compensate
/// gravity`; written to `dir`.
fn panda_script(dir: &Path, compensate: bool, seconds: f64) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
    {gravity}
}}
element hold = cartesian(hand) {{
    stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
    damping   diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
element posture = joint(hand) {{
    stiffness 2 Nm/rad
    damping 1 Nms/rad
    reference start
}}
task hold {{
    phase hold for {seconds} s {{ add hold, posture }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", "),
        gravity = if compensate { "compensate gravity" } else { "" },
    );
    let name = if compensate { "gravity" } else { "plain" };
    let path = dir.join(format!("{name}.imp"));
    std::fs::write(&path, text).expect("script");
    path
}

/// Starts `imp sim-serve` on `domain` with `args` (`--scene ..`, `--robot ..`) and waits for its
/// ready line; its log is `dir/<tag>.log`, its counters `dir/<tag>.json`.
fn start_sim_serve(domain: u16, dir: &Path, tag: &str, args: &[&str]) -> Child {
    let log = dir.join(format!("{tag}.log"));
    let child = imp()
        .args([
            "sim-serve",
            "--loopback-only",
            "--domain",
            &domain.to_string(),
        ])
        // Bounded, so that a failed test leaves no simulator running.
        .args(["--duration", "120"])
        .args(args)
        .arg("--stats")
        .arg(dir.join(format!("{tag}.json")))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).expect("log file"))
        .spawn()
        .expect("start imp sim-serve");
    let ready = wait_until(Duration::from_secs(30), || {
        std::fs::read_to_string(&log).is_ok_and(|s| s.contains("Ctrl-C stops"))
    });
    assert!(
        ready,
        "imp sim-serve did not come up: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    child
}

/// `imp run SCRIPT --backend ros2` on `domain` with `extra` arguments, as a child process.
fn start_run(script: &Path, domain: u16, extra: &[&str]) -> Child {
    imp()
        .arg("run")
        .arg(script)
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--domain", &domain.to_string()])
        .args([
            "--watchdog-ms",
            WATCHDOG_MS,
            "--max-state-age-ms",
            WATCHDOG_MS,
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start imp run --backend ros2")
}

/// Stops sim-serve with SIGINT (it then writes its counters) and returns them.
fn stop_sim_serve(child: Child, dir: &Path, tag: &str) -> serde_json::Value {
    stop_with_sigint(child, "imp sim-serve");
    let text = std::fs::read_to_string(dir.join(format!("{tag}.json"))).expect("counters");
    serde_json::from_str(&text).expect("JSON")
}

#[test]
fn issue_13_start_far_from_the_robot_stops_before_any_torque() {
    let _one_at_a_time = one_robot_at_a_time();
    if reexec_in_netns(
        "issue_13_start_far_from_the_robot_stops_before_any_torque",
        Duration::from_secs(180),
    ) {
        return;
    }
    let dir = tmp("start");
    let script = panda_script(&dir, false, 1.0);
    // The robot rests at q = 0, not at the script's ready pose; its controller takes the arm's
    // 7 joints (the Panda also publishes its two finger joints).
    let urdf = robots::panda_urdf();
    let urdf = urdf.to_string_lossy();
    let serve = start_sim_serve(
        71,
        &dir,
        "serve",
        &["--urdf", &urdf, "--effort-joints", PANDA_JOINTS],
    );
    let out = wait_bounded(
        start_run(&script, 71, &[]),
        Duration::from_secs(60),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_sim_serve(serve, &dir, "serve");
    println!("{stderr}\nsim-serve: {served}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-start-mismatch"), "{stderr}");
    // panda_joint1 starts at 0 like the robot; panda_joint2 is the first one 0.785 rad away.
    assert!(stderr.contains("joint `panda_joint2` is at"), "{stderr}");
    assert!(stderr.contains("--start-tolerance"), "{stderr}");
    assert_eq!(served["num_commands"], 0, "a torque was sent: {served}");
    // Within a wide tolerance the same robot is driven.
    let serve = start_sim_serve(
        71,
        &dir,
        "serve2",
        &["--urdf", &urdf, "--effort-joints", PANDA_JOINTS],
    );
    let out = wait_bounded(
        start_run(&script, 71, &["--start-tolerance", "3"]),
        Duration::from_secs(60),
        "imp run",
    );
    let served = stop_sim_serve(serve, &dir, "serve2");
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert!(served["num_commands"].as_u64() > Some(500), "{served}");
    assert_eq!(served["num_bad_commands"], 0, "{served}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Listens to the Panda's joint states on `domain` (from another participant than imp's).
struct Listener {
    sub: ros2_client::Subscription<JointState>,
    _node: ros2_client::Node,
    _context: ros2_client::Context,
    /// The arm's 7 positions of the newest state.
    q: Option<[f64; 7]>,
    num_states: u64,
}

impl Listener {
    fn new(domain: u16) -> Listener {
        let context = create_context(domain, true).expect("DDS");
        let mut node = create_node(&context, "joint_listener").expect("node");
        let sub = create_subscription::<JointState>(&mut node, "/joint_states", 10).expect("sub");
        Listener {
            sub,
            _node: node,
            _context: context,
            q: None,
            num_states: 0,
        }
    }

    /// Takes every state that arrived; returns the newest arm positions.
    fn poll(&mut self) -> Option<[f64; 7]> {
        while let Ok(Some((m, _))) = self.sub.take() {
            let mut q = [f64::NAN; 7];
            for (k, name) in PANDA_JOINTS.split(',').enumerate() {
                if let Some(i) = m.name.iter().position(|n| n == name) {
                    q[k] = m.position[i];
                }
            }
            self.q = Some(q);
            self.num_states += 1;
        }
        self.q
    }
}

/// Serves the Panda under gravity (scene `compensate gravity`), runs `script` on it, stops
/// the run with Ctrl-C after 4 s and watches the arm through the safe stop until imp has exited.
/// Returns the largest joint deviation (rad) from the pose at Ctrl-C, and imp's stderr. (After
/// imp has gone the robot keeps only a feed-forward g(q), which drifts; that is not measured.)
fn stop_under_gravity(domain: u16, dir: &Path, script: &Path) -> (f64, String) {
    let scene = panda_script(dir, true, 30.0);
    let scene = scene.to_string_lossy();
    // Braked until imp's first command, as a real arm before its controller starts.
    let serve = start_sim_serve(
        domain,
        dir,
        "serve",
        &["--scene", &scene, "--hold-until-command"],
    );
    let mut listener = Listener::new(domain);
    let mut run = start_run(script, domain, &[]);
    std::thread::sleep(Duration::from_secs(4));
    let q0 = listener.poll().expect("no joint state seen");
    let n0 = listener.num_states;
    signal(&run, "-INT");
    let mut max_dev: f64 = 0.0;
    let t0 = Instant::now();
    while run.try_wait().expect("wait").is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "imp run did not stop"
        );
        if let Some(q) = listener.poll() {
            for (a, b) in q.iter().zip(&q0) {
                max_dev = max_dev.max((a - b).abs());
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let stop_s = t0.elapsed().as_secs_f64();
    let num_seen = listener.num_states - n0;
    // The safe stop (0.5 s) and the bridge's last command were watched, state by state.
    assert!(
        num_seen > 100,
        "only {num_seen} states seen in {stop_s:.2} s"
    );
    let out = run.wait_with_output().expect("output");
    let stderr = stderr_of(&out);
    let served = stop_sim_serve(serve, dir, "serve");
    println!("{stderr}\nsim-serve: {served}\nstop took {stop_s:.2} s, {num_seen} states");
    assert_eq!(
        out.status.code(),
        Some(1),
        "a stopped run exits 1: {stderr}"
    );
    assert!(stderr.contains("error[imp::safe-stop]"), "{stderr}");
    assert_eq!(served["num_bad_commands"], 0, "{served}");
    (max_dev, stderr)
}

#[test]
fn issue_13_safe_stop_keeps_gravity_so_the_arm_does_not_fall() {
    let _one_at_a_time = one_robot_at_a_time();
    if reexec_in_netns(
        "issue_13_safe_stop_keeps_gravity_so_the_arm_does_not_fall",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("gravity");
    let script = panda_script(&dir, true, 30.0);
    let (held, _) = stop_under_gravity(72, &dir, &script);
    // Without compensation the same stop drops the arm: the test can fail.
    let plain = panda_script(&dir, false, 30.0);
    let (fell, _) = stop_under_gravity(73, &dir, &plain);
    println!("in the safe stop: compensated arm moved {held:.2e} rad, uncompensated {fell:.4} rad");
    assert!(
        held < 0.02,
        "the compensated arm moved {held} rad after the stop"
    );
    assert!(fell > 0.2, "the uncompensated arm moved only {fell} rad");
    std::fs::remove_dir_all(&dir).ok();
}

/// How many distinct 32-hex-digit GUIDs `text` names (the rendered message may wrap lines).
fn num_guids(text: &str) -> usize {
    let mut seen: Vec<&str> = text
        .split(|c: char| !c.is_ascii_hexdigit())
        .filter(|w| w.len() >= 32)
        .collect();
    seen.sort();
    seen.dedup();
    seen.len()
}

#[test]
fn issue_13_a_second_robot_on_the_domain_stops_the_run() {
    let _one_at_a_time = one_robot_at_a_time();
    if reexec_in_netns(
        "issue_13_a_second_robot_on_the_domain_stops_the_run",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("two-robots");
    let baxter = ["--robot", "baxter", "--effort-joints", BAXTER_LEFT];
    let script = root().join(STEP);
    // Before motion: two robots publish states; the run never starts.
    let a = start_sim_serve(74, &dir, "a", &baxter);
    let b = start_sim_serve(
        74,
        &dir,
        "b",
        &[&baxter[..], &["--initial-q", "left_e1=0.5"]].concat(),
    );
    let out = wait_bounded(
        start_run(&script, 74, &[]),
        Duration::from_secs(60),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let (sa, sb) = (stop_sim_serve(a, &dir, "a"), stop_sim_serve(b, &dir, "b"));
    println!("{stderr}\na: {sa}\nb: {sb}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-second-writer"), "{stderr}");
    assert!(stderr.contains("`/joint_states`"), "{stderr}");
    assert_eq!(num_guids(&stderr), 2, "both writers named: {stderr}");
    // With the address discovery gives for each (all on loopback here).
    assert!(stderr.contains(" at 127.0.0.1:"), "{stderr}");
    assert_eq!(sa["num_commands"], 0, "{sa}");
    assert_eq!(sb["num_commands"], 0, "{sb}");

    // Mid-run: a second robot comes up 1.5 s into the run; the run makes a safe stop.
    let a = start_sim_serve(75, &dir, "a", &baxter);
    let run = start_run(&script, 75, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    let b = start_sim_serve(
        75,
        &dir,
        "b",
        &[&baxter[..], &["--initial-q", "left_e1=0.5"]].concat(),
    );
    let out = wait_bounded(run, Duration::from_secs(60), "imp run");
    let stderr = stderr_of(&out);
    let (sa, _) = (stop_sim_serve(a, &dir, "a"), stop_sim_serve(b, &dir, "b"));
    println!("{stderr}\na: {sa}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-second-writer"), "{stderr}");
    assert!(stderr.contains("error[imp::safe-stop]"), "{stderr}");
    assert!(sa["num_commands"].as_u64() > Some(100), "{sa}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_13_a_second_commander_stops_the_run() {
    let _one_at_a_time = one_robot_at_a_time();
    use imp::backends::ros2::bridge::create_publisher;
    use imp::backends::ros2::msg::Float64MultiArray;
    if reexec_in_netns(
        "issue_13_a_second_commander_stops_the_run",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("two-commanders");
    let baxter = ["--robot", "baxter", "--effort-joints", BAXTER_LEFT];
    let script = root().join(STEP);
    let serve = start_sim_serve(76, &dir, "serve", &baxter);
    // Mid-run: another controller's publisher on the command topic appears 1.5 s in (it need
    // not publish: a matched writer is enough). The run makes a safe stop.
    let first = start_run(&script, 76, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    let context = create_context(76, true).expect("DDS");
    let mut node = create_node(&context, "other_controller").expect("node");
    let _other =
        create_publisher::<Float64MultiArray>(&mut node, "/effort_controller/commands", 10)
            .expect("publisher");
    let first = wait_bounded(first, Duration::from_secs(60), "imp run");
    // Before motion: with that publisher still there, a new run never starts.
    let second = wait_bounded(
        start_run(&script, 76, &[]),
        Duration::from_secs(60),
        "imp run",
    );
    let served = stop_sim_serve(serve, &dir, "serve");
    let (e1, e2) = (stderr_of(&first), stderr_of(&second));
    println!("first: {e1}\nsecond: {e2}\nsim-serve: {served}");
    assert_eq!(first.status.code(), Some(1), "{e1}");
    assert!(e1.contains("imp::ros2-second-writer"), "{e1}");
    assert!(e1.contains("error[imp::safe-stop]"), "{e1}");
    assert_eq!(second.status.code(), Some(1), "{e2}");
    assert!(
        e2.contains("a second commander publishes on `/effort_controller/commands`"),
        "{e2}"
    );
    assert_eq!(num_guids(&e2), 2, "both writers named: {e2}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Publishes `WrenchStamped` readings `force` in `frame` on `/ft` every 2 ms for `duration`.
fn publish_wrenches(
    domain: u16,
    frame: &'static str,
    force: [f64; 3],
    duration: Duration,
) -> std::thread::JoinHandle<u64> {
    use imp::backends::ros2::bridge::create_publisher;
    use imp::backends::ros2::msg::{Header, Time, Vector3, Wrench, WrenchStamped};
    std::thread::spawn(move || {
        let context = create_context(domain, true).expect("DDS");
        let mut node = create_node(&context, "ft_sensor").expect("node");
        let publisher = create_publisher::<WrenchStamped>(&mut node, "/ft", 10).expect("publisher");
        let t0 = Instant::now();
        let mut n = 0;
        while t0.elapsed() < duration {
            let msg = WrenchStamped {
                header: Header {
                    // The sensor's own clock: time since it started.
                    stamp: Time::from_nanos(t0.elapsed().as_nanos() as i64),
                    frame_id: frame.into(),
                },
                wrench: Wrench {
                    force: Vector3 {
                        x: force[0],
                        y: force[1],
                        z: force[2],
                    },
                    torque: Vector3::default(),
                },
            };
            if publisher.publish(msg).is_ok() {
                n += 1;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        n
    })
}

/// The Panda hold with tip-force probes, for the wrench tests.
fn probe_script(dir: &Path) -> PathBuf {
    let plain = panda_script(dir, false, 2.0);
    let text = std::fs::read_to_string(&plain).expect("script")
        + "probe push_x = tip_force(hand).x\nprobe push_z = tip_force(hand).z\n";
    let path = dir.join("probes.imp");
    std::fs::write(&path, text).expect("script");
    path
}

#[test]
fn issue_13_wrench_topic_feeds_tip_force_and_a_silent_sensor_trips_the_watchdog() {
    let _one_at_a_time = one_robot_at_a_time();
    if reexec_in_netns(
        "issue_13_wrench_topic_feeds_tip_force_and_a_silent_sensor_trips_the_watchdog",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("wrench");
    let script = probe_script(&dir);
    let scene = script.to_string_lossy().to_string();
    let wrench = ["--wrench-topic", "hand=/ft"];
    // A base-frame reading: the probes read it as it is.
    let serve = start_sim_serve(77, &dir, "serve", &["--scene", &scene]);
    let sensor = publish_wrenches(77, "panda_link0", [1.5, 0.0, -4.0], Duration::from_secs(20));
    let report = dir.join("report");
    let report_s = report.to_string_lossy().to_string();
    let out = wait_bounded(
        start_run(
            &script,
            77,
            &[&wrench[..], &["--report", &report_s]].concat(),
        ),
        Duration::from_secs(60),
        "imp run",
    );
    let stderr = stderr_of(&out);
    println!("{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("summary.json")).expect("summary"),
    )
    .expect("JSON");
    let mean = |probe: &str| {
        summary["probes"][probe]["per_phase"]["hold"]["mean"]
            .as_f64()
            .unwrap_or_else(|| panic!("no mean of {probe}: {summary}"))
    };
    println!("tip_force means: x {} z {}", mean("push_x"), mean("push_z"));
    assert!((mean("push_x") - 1.5).abs() < 1e-9, "{summary}");
    assert!((mean("push_z") + 4.0).abs() < 1e-9, "{summary}");
    // A reading in a frame the model does not have is refused by name.
    let bogus = publish_wrenches(78, "ft_sensor_frame", [0.0; 3], Duration::from_secs(20));
    let serve2 = start_sim_serve(78, &dir, "serve2", &["--scene", &scene]);
    let out = wait_bounded(
        start_run(&script, 78, &wrench),
        Duration::from_secs(60),
        "imp run",
    );
    let stderr = stderr_of(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-bad-wrench"), "{stderr}");
    assert!(stderr.contains("frame `ft_sensor_frame`"), "{stderr}");
    // A sensor that goes silent during the run (1.5 s after it starts, with the 2 s run) trips
    // the watchdog.
    let serve3 = start_sim_serve(79, &dir, "serve3", &["--scene", &scene]);
    let short = publish_wrenches(79, "panda_link0", [0.0; 3], Duration::from_millis(1500));
    let t0 = Instant::now();
    let out = wait_bounded(
        start_run(&script, 79, &wrench),
        Duration::from_secs(60),
        "imp run",
    );
    let stderr = stderr_of(&out);
    println!("{stderr}\nrun took {:?}", t0.elapsed());
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no fresh wrench on `/ft`"), "{stderr}");
    for (s, tag) in [(serve, "serve"), (serve2, "serve2"), (serve3, "serve3")] {
        stop_sim_serve(s, &dir, tag);
    }
    for h in [sensor, bogus, short] {
        let _ = h.join();
    }
    std::fs::remove_dir_all(&dir).ok();
}
