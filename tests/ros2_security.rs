//! Issue 13, DDS Security (SROS2) end to end in a network namespace: a secured `imp sim-serve`
//! and a secured `imp run`, with a keystore made by the openssl recipe of `docs/robots.md`,
//! complete the task while an unsecured Cyclone DDS participant and a participant of another CA
//! publish fake states, which never reach the run; without security the same intruder stops the
//! run. Bad keystores, enclaves and files, and a topic the permissions do not grant, are
//! `imp::ros2-security`.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

use ros2_support::{reexec_in_netns, stderr_of, stop_with_sigint, wait_bounded, wait_until};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const BAXTER_LEFT: &str = "left_s0,left_s1,left_e0,left_e1,left_w0,left_w1,left_w2";
const STEP: &str = "tests/fixtures/ros2_step.imp";
/// As in tests/ros2_e2e.rs: survives a descheduled process on this shared machine.
const WATCHDOG_MS: &str = "150";
/// Where the unsecured intruder puts every joint, rad: far from anything the step task reaches.
const FAKE_Q: f64 = 1.0;
/// Where the other CA's simulated robot starts `left_e1`, rad.
const ROGUE_E1: f64 = 0.5;

fn root() -> PathBuf {
    robots::crate_dir()
}

fn imp() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    for v in [
        "ROS_DOMAIN_ID",
        "ROS_SECURITY_ENABLE",
        "ROS_SECURITY_KEYSTORE",
        "ROS_SECURITY_ENCLAVE_OVERRIDE",
    ] {
        c.env_remove(v);
    }
    c.current_dir(root());
    c
}

fn tmp(name: &str) -> PathBuf {
    robots::fresh_dir("ros2-sec", name)
}

/// The openssl recipe of `docs/robots.md` (the `sh` block after its marker comment).
fn docs_recipe() -> String {
    let doc = std::fs::read_to_string(root().join("docs/robots.md")).expect("docs/robots.md");
    let after = doc
        .split_once("<!-- sros2-openssl-recipe -->")
        .expect("the recipe marker in docs/robots.md")
        .1;
    let body = after
        .split_once("```sh\n")
        .expect("the recipe's sh block")
        .1;
    body.split_once("```")
        .expect("the end of the recipe's block")
        .0
        .to_string()
}

/// Runs the documented recipe in `dir`, which then holds `keystore/`; returns its path.
fn make_keystore(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).expect("keystore parent");
    let out = Command::new("bash")
        .args(["-e", "-c", &docs_recipe()])
        .current_dir(dir)
        .output()
        .expect("run bash");
    assert!(
        out.status.success(),
        "the docs/robots.md openssl recipe failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ks = dir.join("keystore");
    for f in ["cert.pem", "key.pem", "permissions.p7s", "governance.p7s"] {
        assert!(ks.join("enclaves/imp").join(f).is_file(), "no {f}");
        assert!(ks.join("enclaves/robot").join(f).is_file(), "no {f}");
    }
    ks
}

/// `imp sim-serve` of Baxter's left arm on `domain` with `args`; waits for its ready line. Its
/// log is `dir/<tag>.log`, its counters `dir/<tag>.json`.
fn start_sim_serve(domain: u16, dir: &Path, tag: &str, args: &[&str]) -> Child {
    let log = dir.join(format!("{tag}.log"));
    let child = imp()
        .args([
            "sim-serve",
            "--loopback-only",
            "--domain",
            &domain.to_string(),
        ])
        .args(["--duration", "120", "--robot", "baxter"])
        .args(["--effort-joints", BAXTER_LEFT])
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
        "imp sim-serve `{tag}` did not come up: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    child
}

/// The unsecured Cyclone DDS participant publishing fake states for `seconds`.
fn start_intruder(domain: u16, seconds: f64) -> Child {
    Command::new(ros2_support::python_with_cyclonedds())
        .arg(ros2_support::peer_script("cyclone_peer.py"))
        .args(["intruder", "--domain", &domain.to_string()])
        .args(["--joints", BAXTER_LEFT, "--position", &FAKE_Q.to_string()])
        .args(["--seconds", &seconds.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Cyclone intruder")
}

fn intruder_report(child: Child) -> serde_json::Value {
    let out = wait_bounded(child, Duration::from_secs(60), "the Cyclone intruder");
    assert!(
        out.status.success(),
        "intruder failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("intruder JSON")
}

/// `imp run` of the step script over ROS 2 on `domain`, with `extra` arguments.
fn start_run(domain: u16, extra: &[&str]) -> Child {
    imp()
        .arg("run")
        .arg(STEP)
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

/// Each left-arm joint's measured trajectory from the run's trace.
fn left_joint_traces(trace: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(trace).expect("trace.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    BAXTER_LEFT
        .split(',')
        .map(|j| {
            let k = header
                .iter()
                .position(|h| *h == format!("q.{j}"))
                .unwrap_or_else(|| panic!("no column q.{j}"));
            let q = rows
                .iter()
                .map(|r| r[k].parse::<f64>().expect("a number"))
                .collect();
            (j.to_string(), q)
        })
        .collect()
}

#[test]
fn issue_13_secured_run_ignores_participants_without_credentials() {
    if reexec_in_netns(
        "issue_13_secured_run_ignores_participants_without_credentials",
        Duration::from_secs(300),
    ) {
        return;
    }
    let dir = tmp("secured");
    let ks = make_keystore(&dir.join("trusted"));
    let rogue = make_keystore(&dir.join("rogue"));
    let (ks_s, rogue_s) = (ks.to_string_lossy(), rogue.to_string_lossy());
    let robot = start_sim_serve(
        92,
        &dir,
        "robot",
        &["--keystore", &ks_s, "--enclave", "/robot"],
    );
    // A robot of another CA, with every file an enclave needs, started elsewhere.
    let e1 = format!("left_e1={ROGUE_E1}");
    let foreign = start_sim_serve(
        92,
        &dir,
        "foreign",
        &[
            "--keystore",
            &rogue_s,
            "--enclave",
            "/robot",
            "--initial-q",
            &e1,
        ],
    );
    let intruder = start_intruder(92, 12.0);
    std::thread::sleep(Duration::from_millis(1000));
    let report = dir.join("report");
    let report_s = report.to_string_lossy();
    let out = wait_bounded(
        start_run(
            92,
            &[
                "--keystore",
                &ks_s,
                "--enclave",
                "/imp",
                "--report",
                &report_s,
            ],
        ),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let fake = intruder_report(intruder);
    let served = stop_sim_serve(robot, &dir, "robot");
    let foreign_served = stop_sim_serve(foreign, &dir, "foreign");
    println!("{stderr}\nintruder: {fake}\nrobot: {served}\nforeign: {foreign_served}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    // The fake states were really sent, all through the run, and never matched a reader.
    assert!(fake["sent"].as_u64() > Some(2000), "{fake}");
    assert_eq!(fake["max_matched_readers"], 0, "{fake}");
    assert_eq!(fake["max_matched_writers"], 0, "{fake}");
    assert_eq!(fake["commands_read"], 0, "{fake}");
    // The secured robot was commanded; the other CA's robot heard no command.
    assert!(served["num_commands"].as_u64() > Some(1000), "{served}");
    assert_eq!(foreign_served["num_commands"], 0, "{foreign_served}");
    assert!(foreign_served["num_states_published"].as_u64() > Some(1000));
    let bridge: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("bridge.json")).expect("bridge.json"),
    )
    .expect("JSON");
    assert_eq!(bridge["num_foreign_state_samples"], 0, "{bridge}");
    assert!(
        bridge["security"]
            .as_str()
            .is_some_and(|s| s.starts_with("enclave /imp of keystore")),
        "{bridge}"
    );
    assert!(
        bridge["num_states_received"].as_u64() > Some(1000),
        "{bridge}"
    );
    // No measured joint ever jumped towards the fake states: the step moves each left joint
    // by less than 0.2 rad, in steps of a few mrad per tick.
    for (joint, q) in left_joint_traces(&report.join("trace.csv")) {
        let far = q.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let step = q
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        println!("{joint}: |q| <= {far:.4} rad, largest tick step {step:.5} rad");
        assert!(far < 0.3, "{joint} reached {far} rad");
        assert!(step < 0.05, "{joint} jumped {step} rad in one tick");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The test above can fail: without security the same intruder's writer is matched, and its
/// states stop the run as a second writer of `/joint_states`.
#[test]
fn issue_13_without_security_the_intruder_reaches_the_run() {
    if reexec_in_netns(
        "issue_13_without_security_the_intruder_reaches_the_run",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("unsecured");
    let robot = start_sim_serve(93, &dir, "robot", &[]);
    let intruder = start_intruder(93, 8.0);
    std::thread::sleep(Duration::from_millis(1000));
    let out = wait_bounded(start_run(93, &[]), Duration::from_secs(60), "imp run");
    let stderr = stderr_of(&out);
    let fake = intruder_report(intruder);
    let served = stop_sim_serve(robot, &dir, "robot");
    println!("{stderr}\nintruder: {fake}\nrobot: {served}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-second-writer"), "{stderr}");
    assert!(stderr.contains("`/joint_states`"), "{stderr}");
    assert!(fake["max_matched_readers"].as_u64() >= Some(1), "{fake}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A keystore, enclave or file that cannot be used, and a topic the enclave's permissions do
/// not grant, stop imp before motion with `imp::ros2-security` and a help line, never a panic.
#[test]
fn issue_13_bad_keystores_are_clear_errors() {
    if reexec_in_netns(
        "issue_13_bad_keystores_are_clear_errors",
        Duration::from_secs(180),
    ) {
        return;
    }
    let dir = tmp("bad");
    let ks = make_keystore(&dir.join("trusted"));
    let other = make_keystore(&dir.join("other"));
    let run = |keystore: &Path, enclave: &str| -> String {
        let out = wait_bounded(
            start_run(
                94,
                &[
                    "--keystore",
                    &keystore.to_string_lossy(),
                    "--enclave",
                    enclave,
                    "--connect-timeout",
                    "2",
                ],
            ),
            Duration::from_secs(60),
            "imp run",
        );
        let stderr = stderr_of(&out);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(stderr.contains("help:"), "{stderr}");
        stderr
    };
    let e = run(&dir.join("missing"), "/imp");
    assert!(
        e.contains("imp::ros2-security") && e.contains("is not a folder"),
        "{e}"
    );
    let e = run(&ks, "/nobody");
    assert!(e.contains("has no enclave `/nobody`"), "{e}");
    let e = run(&ks, "imp");
    assert!(e.contains("not an enclave name"), "{e}");
    // A broken certificate, and one of another CA: RustDDS refuses the local identity.
    std::fs::write(
        ks.join("enclaves/imp/cert.pem"),
        "-----BEGIN CERTIFICATE-----\nMIIBnotacert\n-----END CERTIFICATE-----\n",
    )
    .expect("write");
    let e = run(&ks, "/imp");
    assert!(
        e.contains("imp::ros2-security") && e.contains("X.509"),
        "{e}"
    );
    std::fs::copy(
        other.join("enclaves/imp/cert.pem"),
        ks.join("enclaves/imp/cert.pem"),
    )
    .expect("copy");
    let e = run(&ks, "/imp");
    assert!(e.contains("does not verify against identity CA"), "{e}");
    std::fs::write(ks.join("enclaves/imp/key.pem"), "").expect("write");
    let e = run(&ks, "/imp");
    assert!(e.contains("is not a PEM private key"), "{e}");
    // The robot's side with the controller's enclave: its permissions do not grant publishing
    // the states.
    let out = wait_bounded(
        imp()
            .args([
                "sim-serve",
                "--loopback-only",
                "--domain",
                "94",
                "--duration",
                "5",
            ])
            .args(["--robot", "baxter", "--effort-joints", BAXTER_LEFT])
            .arg("--keystore")
            .arg(&other)
            .args(["--enclave", "/imp"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("sim-serve"),
        Duration::from_secs(60),
        "imp sim-serve",
    );
    let e = stderr_of(&out);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(
        e.contains("imp::ros2-security") && e.contains("cannot publish on `/joint_states`"),
        "{e}"
    );
    // A secured run and an unsecured robot do not hear each other.
    let robot = start_sim_serve(95, &dir, "plain", &[]);
    let out = wait_bounded(
        start_run(
            95,
            &[
                "--keystore",
                &other.to_string_lossy(),
                "--enclave",
                "/imp",
                "--connect-timeout",
                "3",
            ],
        ),
        Duration::from_secs(60),
        "imp run",
    );
    let e = stderr_of(&out);
    let served = stop_sim_serve(robot, &dir, "plain");
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(
        e.contains("imp::ros2-no-robot") && e.contains("enclave /imp"),
        "{e}"
    );
    assert_eq!(served["num_commands"], 0, "{served}");
    std::fs::remove_dir_all(&dir).ok();
}
