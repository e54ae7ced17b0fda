//! `imp run` end to end on the Rapier backend: report files, summary fields, determinism and bad input.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn imp() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_hello(report: &Path, seed: &str) -> std::process::Output {
    imp()
        .args([
            "run",
            "tasks/hello.imp",
            "--quiet",
            "--max-time",
            "1.5",
            "--seed",
            seed,
            "--report",
        ])
        .arg(report)
        .current_dir(root())
        .output()
        .expect("imp runs")
}

#[test]
fn hello_writes_trace_summary_and_plots() {
    let dir = tmp("hello");
    let out = run_hello(&dir, "3");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "imp run failed: {stderr}");
    assert!(stderr.contains("ticks"), "no summary line: {stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["backend"], "sim");
    assert_eq!(summary["seed"], 3);
    assert_eq!(summary["safety"]["safe_stop"], false);
    let ticks = summary["ticks"].as_u64().unwrap();
    assert!((1400..=1600).contains(&ticks), "ticks {ticks}");
    assert!(summary["sim_time_s"].as_f64().unwrap() >= 1.49);
    assert_eq!(summary["phases"][0]["name"], "hold");
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..2], &["t", "phase"]);
    for col in [
        "q.left_s0",
        "qd.left_w2",
        "tau.left_e1",
        "left.x",
        "left.x0.z",
        "left.cond",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() >= 140, "{} rows", rows.len());
    // The hand is held where it started: x stays at x0.
    let (ix, ix0) = (
        header.iter().position(|c| *c == "left.x").unwrap(),
        header.iter().position(|c| *c == "left.x0.x").unwrap(),
    );
    for r in &rows {
        let (x, x0): (f64, f64) = (r[ix].parse().unwrap(), r[ix0].parse().unwrap());
        assert!((x - x0).abs() < 1e-3, "x {x} drifted from x0 {x0}");
    }
    for svg in [
        "left_x.svg",
        "left_y.svg",
        "left_z.svg",
        "left_torques.svg",
        "condition.svg",
    ] {
        let s = std::fs::read_to_string(dir.join(svg)).unwrap_or_default();
        assert!(s.contains("<svg"), "{svg} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn same_script_and_seed_give_the_same_trace() {
    let (a, b) = (tmp("det-a"), tmp("det-b"));
    assert!(run_hello(&a, "7").status.success());
    assert!(run_hello(&b, "7").status.success());
    let ta = std::fs::read(a.join("trace.csv")).unwrap();
    let tb = std::fs::read(b.join("trace.csv")).unwrap();
    assert!(!ta.is_empty());
    assert!(ta == tb, "traces differ for the same seed");
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn bad_inputs_are_clear_errors() {
    let out = imp()
        .args(["run", "no/such/file.imp"])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("imp::unreadable-input"));

    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("bad.imp");
    std::fs::write(&script, "robot r = urdf(\"package://baxter_description/urdf/baxter.urdf\") {\n  arm left = chain(base -> left_gripper)\n}\nelement e = cartesian(left) { stiffness 500 N/m }\ntask t { phase p for 1 s { add nope } }\n").unwrap();
    let out = imp()
        .arg("run")
        .arg(&script)
        .arg("--quiet")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("nope"),
        "the error names the unknown element: {stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_4_non_finite_torque_safe_stops_and_names_the_element_and_line() {
    let dir = tmp("nan");
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("nan.imp");
    // A stiffness at the edge of f64 and a 10 m reference jump overflow to an infinite torque.
    std::fs::write(
        &script,
        r#"robot baxter = urdf("package://baxter_description/urdf/baxter.urdf", "package://hpp-baxter/urdf/baxter.urdf") {
    arm left = chain(base -> left_gripper)
}
element calm = joint(left) { stiffness 1 Nm/rad  damping 1 Nms/rad  reference start }
element wild = cartesian(left) {
    stiffness diag(1e308 N/m, 1e308 N/m, 1e308 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
    damping diag(10 Ns/m, 10 Ns/m, 10 Ns/m, 0.3 Nms/rad, 0.3 Nms/rad, 0.3 Nms/rad)
    reference start
}
task t {
    phase hold for 0.5 s { add calm }
    phase jump for 1 s { add wild  move wild.reference by [10 m, 0, 0] }
}
"#,
    )
    .unwrap();
    let report = dir.join("report");
    let out = imp()
        .arg("run")
        .arg(&script)
        .args(["--quiet", "--decimate", "1", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["safety"]["safe_stop"], true);
    let reason = summary["safety"]["reason"].as_str().unwrap();
    assert!(
        reason.contains("`wild`") && reason.contains("nan.imp:5"),
        "reason must name the element and its line: {reason}"
    );
    // Everything up to the fault is in the trace, then the safe stop's rows.
    let trace = std::fs::read_to_string(report.join("trace.csv")).unwrap();
    let phases: Vec<&str> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    let first_stop = phases
        .iter()
        .position(|p| *p == "safe-stop")
        .expect("safe-stop rows");
    assert!(
        phases[..first_stop]
            .iter()
            .filter(|p| **p == "hold")
            .count()
            >= 499
    );
    assert!(phases[first_stop..].iter().all(|p| *p == "safe-stop"));
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let tau_cols: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("tau."))
        .collect();
    assert!(!tau_cols.is_empty());
    let taus: Vec<f64> = trace
        .lines()
        .skip(1)
        .flat_map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            tau_cols
                .iter()
                .map(|&i| v[i].parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(
        taus.iter().all(|v| v.is_finite()),
        "no NaN or Inf reaches the trace's commanded torques"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_4_ctrl_c_stops_safely_and_keeps_the_trace() {
    stops_safely_on("-INT", "interrupted by Ctrl-C");
}

#[test]
fn issue_26_sigterm_and_sighup_stop_as_safely_as_ctrl_c() {
    stops_safely_on("-TERM", "stopped by SIGTERM");
    stops_safely_on("-HUP", "stopped by SIGHUP");
}

/// Runs hello.imp in real time, sends `signal` once it is under way, and checks the safe stop:
/// exit status 1, `reason` in summary.json and on stderr, and every tick in the trace.
fn stops_safely_on(signal: &str, reason: &str) {
    let dir = tmp(&format!("sig{signal}"));
    let child = imp()
        .args([
            "run",
            "tasks/hello.imp",
            "--quiet",
            "--realtime",
            "--decimate",
            "1",
            "--report",
        ])
        .arg(&dir)
        .current_dir(root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way, then press Ctrl-C.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let rows = std::fs::read_to_string(dir.join("trace.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if rows > 1000 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the run did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(reason), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["safety"]["safe_stop"], true);
    assert_eq!(summary["safety"]["reason"], reason);
    let t_end = summary["sim_time_s"].as_f64().unwrap();
    assert!(t_end < 9.0, "stopped early, at {t_end} s");
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let times: Vec<f64> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        times.windows(2).all(|w| w[1] > w[0]),
        "trace rows are in time order"
    );
    assert!(trace.lines().last().unwrap().contains(",safe-stop,"));
    // Nothing recorded is lost: one row per tick from the start to the end of the safe stop.
    assert!(
        (times.len() as f64 - (t_end * 1000.0 + 1.0)).abs() <= 2.0,
        "{} rows for {t_end} s",
        times.len()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_4_output_into_a_closed_pipe_does_not_panic() {
    for args in [
        &["compile", "tasks/shoeshine.imp"][..],
        &["check", "--format", "json", "tasks/shoeshine.imp"][..],
    ] {
        let mut child = imp()
            .args(args)
            .current_dir(root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before anything is written.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_ne!(out.status.code(), Some(101), "{args:?} panicked");
    }
}

/// A `limit` in a phase holds from that phase on and a later one replaces it: joint torques
/// that reach tens of N·m in the first phase stay within 5 N·m in the second and within 10 N·m
/// (and above 5) in the third.
#[test]
fn phase_limit_holds_from_its_phase_on() {
    let dir = tmp("phase-limit");
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("limits.imp");
    std::fs::write(
        &script,
        r#"
robot baxter = urdf("package://baxter_description/urdf/baxter.urdf", "package://hpp-baxter/urdf/baxter.urdf") {
    arm left = chain(base -> left_gripper)
    rate 1 kHz
}
element posture = joint(left) {
    stiffness [40, 40, 40, 40, 3, 3, 3] Nm/rad
    damping [1, 1, 1, 1, 0.1, 0.1, 0.1] Nms/rad
    reference [-0.5, 0.8, -1.3, 1.8, 0.4, -1.1, -1.8] rad
}
task limits {
    phase free for 0.3 s { add posture }
    phase tight for 0.3 s { limit joint_torque 5 Nm on left }
    phase looser for 0.3 s { limit joint_torque 10 Nm on left }
}
"#,
    )
    .unwrap();
    let report = dir.join("report");
    let out = imp()
        .args(["run", "--quiet", "--report"])
        .arg(&report)
        .arg(&script)
        .output()
        .expect("imp runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trace = imp::runtime::trace::Trace::read(&report.join("trace.csv")).unwrap();
    let tau: Vec<&[f64]> = trace
        .columns
        .iter()
        .filter(|c| c.starts_with("tau.left_"))
        .map(|c| trace.column(c).unwrap())
        .collect();
    assert_eq!(tau.len(), 7, "{:?}", trace.columns);
    let mut peak = std::collections::HashMap::<&str, f64>::new();
    for (row, phase) in trace.phase.iter().enumerate() {
        let m = tau.iter().map(|c| c[row].abs()).fold(0.0, f64::max);
        let p = peak.entry(phase.as_str()).or_insert(0.0);
        *p = p.max(m);
    }
    eprintln!("peak |tau| per phase: {peak:?}");
    assert!(peak["free"] > 20.0, "{peak:?}");
    assert!(peak["tight"] <= 5.0 + 1e-9, "{peak:?}");
    assert!(
        peak["looser"] > 5.0 + 1e-6 && peak["looser"] <= 10.0 + 1e-9,
        "{peak:?}"
    );
}

/// The `policy` field (41st) of `/proc/PID/stat`: 1 is SCHED_FIFO.
fn sched_policy(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 2..];
    rest.split(' ').nth(41 - 3)?.parse().ok()
}

#[test]
fn issue_26_rt_priority_puts_the_loop_on_sched_fifo_or_says_how_to_grant_it() {
    let dir = tmp("rt");
    // As root (CI, this machine) the request is granted: the ticking thread is SCHED_FIFO.
    let is_root = std::fs::read_to_string("/proc/self/status").is_ok_and(|s| {
        s.lines()
            .any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0"))
    });
    let mut child = imp()
        .args([
            "run",
            "tasks/hello.imp",
            "--quiet",
            "--realtime",
            "--rt-priority",
            "20",
            "--cpu",
            "0",
            "--report",
        ])
        .arg(&dir)
        .current_dir(root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    let mut policy = None;
    while std::time::Instant::now() < deadline && child.try_wait().unwrap().is_none() {
        let rows = std::fs::read_to_string(dir.join("trace.csv")).map_or(0, |t| t.lines().count());
        if rows > 200 {
            policy = sched_policy(child.id());
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if is_root {
        assert_eq!(policy, Some(1), "the loop is not SCHED_FIFO: {stderr}");
    } else {
        assert!(
            stderr.contains("imp::rt-setup") && stderr.contains("help"),
            "{stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
