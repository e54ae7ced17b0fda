//! The language for real tasks (issue 14) in the simulator: compound conditions (`and`, `or`,
//! `not`, parentheses, `elapsed`, inline probes, `distance(E) > D`) end phases when they should.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use std::path::PathBuf;
use std::process::{Command, Output};

/// The Baxter robot block with the model the tests use.
fn baxter_robot() -> String {
    let urdf = robots::baxter_urdf();
    format!(
        "robot baxter = urdf(\"{}\") {{\n    arm left = chain(base -> left_gripper)\n    rate 1 kHz\n    armature left = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2\n}}\n",
        urdf.display()
    )
}

const HOLD: &str = "element hold = cartesian(left) {
    stiffness diag(300 N/m, 300 N/m, 300 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
    damping diag(20 Ns/m, 20 Ns/m, 20 Ns/m, 0.3 Nms/rad, 0.3 Nms/rad, 0.3 Nms/rad)
}
";

/// Writes `body` after the robot and the `hold` element, runs it and returns the output and
/// the parsed summary (if written).
fn run(name: &str, body: &str) -> (Output, Option<serde_json::Value>) {
    let dir = std::env::temp_dir().join(format!("imp-lang-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let script: PathBuf = dir.join(format!("{name}.imp"));
    std::fs::write(&script, format!("{}{HOLD}{body}", baxter_robot())).expect("script");
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    let out = c
        .args(["run", "--quiet", "--report"])
        .arg(dir.join("report"))
        .arg(&script)
        .output()
        .expect("imp runs");
    let summary = std::fs::read_to_string(dir.join("report/summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok());
    (out, summary)
}

fn phase_times(summary: &serde_json::Value) -> Vec<(String, f64, f64)> {
    summary["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(|p| {
            (
                p["name"].as_str().unwrap_or_default().to_string(),
                p["start_s"].as_f64().unwrap_or(f64::NAN),
                p["end_s"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

#[test]
fn issue_14_compound_conditions_end_phases_on_time() {
    let (out, summary) = run(
        "conditions",
        "probe height = tip_position(left).z
task t {
    phase a until time > 0.3 s and elapsed > 0.8 s timeout 5 s { add hold }
    phase b until (elapsed > 1.0 s or time > 4 s) and not distance(hold) > 5 cm timeout 5 s { }
    phase c until tip_position(left).z < 10 m and height > -10 m timeout 5 s { }
    phase d until not (time < 0.25 s) timeout 5 s { }
}
",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let phases = phase_times(&summary.expect("summary.json"));
    let names: Vec<&str> = phases.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["a", "b", "c", "d"], "{phases:?}");
    let near = |x: f64, want: f64| (x - want).abs() <= 0.0025;
    // `time > 0.3 s` holds from 0.3 s, `elapsed > 0.8 s` only from 0.8 s: `and` waits for both.
    assert!(near(phases[0].2, 0.8), "{phases:?}");
    // `elapsed > 1.0 s` (not `time > 4 s`), while the hand stays within 5 cm of its reference.
    assert!(near(phases[1].2, 1.0), "{phases:?}");
    // An inline probe that holds at once ends the phase on its first tick.
    assert!(phases[2].2 - phases[2].1 <= 0.0025, "{phases:?}");
    // `not (time < 0.25 s)`.
    assert!(near(phases[3].2 - phases[3].1, 0.25), "{phases:?}");
}

/// The guarded task: home, an out-and-back stroke repeated 3 times, wait to be pushed, and
/// retreat when the hand is pushed 3 cm off its reference; with a push too weak, the wait times
/// out and the task fails.
fn guarded(push_n: f64) -> String {
    format!(
        "task guarded {{
    phase home for 0.5 s {{ add hold }}
    repeat 3 {{
        phase out for 0.2 s {{ move hold.reference by [0, 2 cm, 0] over 0.2 s }}
        phase back for 0.2 s {{ move hold.reference by [0, -2 cm, 0] over 0.2 s }}
    }}
    phase wait timeout 2 s {{
        push left with [0, {push_n} N, 0] for 0.5 s after 0.2 s
        when distance(hold) > 3 cm goto retreat
        on timeout fail \"the push never moved the hand\"
    }}
    phase skipped for 1 s {{ }}
    phase retreat for 0.5 s {{ move hold.reference by [0, 0, 5 cm] over 0.5 s }} then succeed
}}
"
    )
}

/// `name` or `name#pass` of a summary phase.
fn label(p: &serde_json::Value) -> String {
    let name = p["name"].as_str().unwrap_or_default();
    match p["pass"].as_u64() {
        Some(k) => format!("{name}#{k}"),
        None => name.to_string(),
    }
}

#[test]
fn issue_14_push_fires_when_goto_retreat() {
    let (out, summary) = run("guarded", &guarded(40.0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = summary.expect("summary.json");
    let phases = s["phases"].as_array().expect("phases");
    let names: Vec<String> = phases.iter().map(label).collect();
    // Three passes of the stroke; `skipped` comes after `wait` in the script, but the reaction
    // jumps over it.
    assert_eq!(
        names,
        [
            "home", "out#1", "back#1", "out#2", "back#2", "out#3", "back#3", "wait", "retreat"
        ],
        "{s}"
    );
    for p in &phases[..7] {
        assert_eq!(p["ended_by"], "duration", "{p}");
    }
    let phases = &phases[6..];
    assert_eq!(phases[1]["ended_by"], "reaction");
    // The script line of the `when` statement.
    let script = format!("{}{HOLD}{}", baxter_robot(), guarded(40.0));
    let when_line = script
        .lines()
        .position(|l| l.contains("when distance(hold)"))
        .map(|i| i + 1)
        .unwrap();
    assert_eq!(phases[1]["reaction_line"], when_line, "{s}");
    assert_eq!(phases[2]["ended_by"], "duration");
    // The push starts 0.2 s into `wait`; 40 N against 300 N/m moves the hand 3 cm well
    // before the 2 s timeout.
    let wait = phases[1]["end_s"].as_f64().unwrap() - phases[1]["start_s"].as_f64().unwrap();
    assert!(wait > 0.2 && wait < 1.0, "wait lasted {wait} s");
    assert_eq!(s["outcome"]["status"], "succeeded", "{s}");
    // The trace's phase column names the passes.
    let dir = std::env::temp_dir().join(format!("imp-lang-{}-guarded", std::process::id()));
    let trace = std::fs::read_to_string(dir.join("report/trace.csv")).expect("trace.csv");
    let mut column: Vec<&str> = trace
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1))
        .collect();
    column.dedup();
    assert_eq!(
        column,
        [
            "home", "out#1", "back#1", "out#2", "back#2", "out#3", "back#3", "wait", "retreat"
        ]
    );
    assert!(s["outcome"]["message"].is_null());
}

#[test]
fn issue_14_weak_push_times_out_and_fails() {
    let (out, summary) = run("guarded_weak", &guarded(4.0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("error[imp::task-failed]")
            && stderr.contains("the push never moved the hand")
            && stderr.contains("`wait`"),
        "{stderr}"
    );
    let s = summary.expect("summary.json");
    let phases = s["phases"].as_array().expect("phases");
    let names: Vec<String> = phases.iter().map(label).collect();
    assert_eq!(
        names,
        [
            "home", "out#1", "back#1", "out#2", "back#2", "out#3", "back#3", "wait"
        ],
        "{s}"
    );
    let phases = &phases[6..];
    assert_eq!(phases[1]["ended_by"], "timeout");
    let wait = phases[1]["end_s"].as_f64().unwrap() - phases[1]["start_s"].as_f64().unwrap();
    assert!((wait - 2.0).abs() < 0.0025, "wait lasted {wait} s");
    assert_eq!(s["outcome"]["status"], "failed");
    assert_eq!(s["outcome"]["message"], "the push never moved the hand");
}

/// The tip's mean `y` (m) over phase `phase` of a run's summary (probe `y`).
fn mean_y(s: &serde_json::Value, phase: &str) -> f64 {
    s["probes"]["y"]["per_phase"][phase]["mean"]
        .as_f64()
        .unwrap_or(f64::NAN)
}

#[test]
fn issue_14_repeat_until_stops_after_the_pass_that_reaches_the_target() {
    // Where the hand rests: the loop's target is 3.5 cm to its left.
    let (out, summary) = run(
        "until_home",
        "probe y = tip_position(left).y\ntask t { phase home for 0.5 s { add hold } }\n",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let y0 = mean_y(&summary.expect("summary.json"), "home");
    assert!(y0.is_finite(), "no y probe");
    // Each pass of `step` moves the reference 1 cm and lets the hand follow for 0.3 s (the soft
    // hand lags: about 5 mm per pass); the loop stops after the pass that brings it past 3.5 cm,
    // before its `max 10`.
    let body = format!(
        "probe y = tip_position(left).y
let y_stop = {} m
sequence step(dy: cm, t: s) {{
    phase go for t {{ move hold.reference by [0, dy, 0] over t }}
    phase settle for 0.3 s {{ }}
}}
task t {{
    phase home for 0.5 s {{ add hold }}
    repeat until y > y_stop max 10 {{ run step(1 cm, 0.2 s) }}
    phase rest for 0.3 s {{ }}
}}
",
        y0 + 0.035
    );
    let (out, summary) = run("until", &body);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = summary.expect("summary.json");
    let labels: Vec<String> = s["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(label)
        .collect();
    // Passes 1..=n, then `rest`: the loop stopped early, after pass n.
    let n = (labels.len() - 2) / 2;
    let mut want = vec!["home".to_string()];
    for k in 1..=n {
        want.push(format!("go#{k}"));
        want.push(format!("settle#{k}"));
    }
    want.push("rest".into());
    assert_eq!(labels, want);
    assert!((2..10).contains(&n), "{n} passes");
    // Measured in the trace: the hand's y at the end of each pass. Every pass before the last
    // ended short of the target; the last one past it.
    let trace = std::fs::read_to_string(
        std::env::temp_dir()
            .join(format!("imp-lang-{}-until", std::process::id()))
            .join("report/trace.csv"),
    )
    .expect("trace.csv");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = header
        .iter()
        .position(|c| *c == "probe.y")
        .expect("probe.y");
    let mut end_y: Vec<(String, f64)> = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let y = f[col].parse::<f64>().unwrap_or(f64::NAN);
        match end_y.last_mut() {
            Some(last) if last.0 == f[1] => last.1 = y,
            _ => end_y.push((f[1].to_string(), y)),
        }
    }
    let stop = y0 + 0.035;
    for k in 1..=n {
        let y = end_y
            .iter()
            .find(|e| e.0 == format!("settle#{k}"))
            .map_or(f64::NAN, |e| e.1);
        eprintln!("pass {k}: y - y0 = {:.4} m at its end", y - y0);
        if k < n {
            assert!(y < stop + 1e-4, "pass {k} already reached the target: {y}");
        } else {
            assert!(y > stop - 1e-4, "the last pass {k} ended short: {y}");
        }
    }
}

#[test]
fn issue_14_repeat_until_runs_at_most_max_passes() {
    let (out, summary) = run(
        "until_max",
        "task t {
    phase home for 0.2 s { add hold }
    repeat until elapsed > 100 s max 3 { phase tick for 0.1 s { } }
    phase rest for 0.1 s { }
}
",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary.expect("summary.json");
    let labels: Vec<String> = s["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(label)
        .collect();
    assert_eq!(labels, ["home", "tick#1", "tick#2", "tick#3", "rest"]);
}

/// The last trace row of each phase of a run in `imp-lang-PID-NAME`, as column → value.
fn phase_ends(name: &str) -> Vec<(String, std::collections::HashMap<String, f64>)> {
    let mut out: Vec<(String, std::collections::HashMap<String, f64>)> = Vec::new();
    for (phase, row) in trace_rows(name) {
        match out.last_mut() {
            Some(last) if last.0 == phase => last.1 = row,
            _ => out.push((phase, row)),
        }
    }
    out
}

#[test]
fn issue_14_move_by_rpy_rotates_in_place_and_in_tool_offsets_in_the_tip_frame() {
    // Stiffer rotational gains than HOLD's, so that the hand reaches the commanded rotation.
    let body = "task t {
    phase home for 1 s {
        add hold
        retune hold {
            stiffness diag(600 N/m, 600 N/m, 600 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
            damping diag(40 Ns/m, 40 Ns/m, 40 Ns/m, 1 Nms/rad, 1 Nms/rad, 1 Nms/rad)
        } over 0.5 s
    }
    phase turn for 3 s { move hold.reference by rpy(0, 0, 30 deg) over 2 s }
    phase tool for 2 s { move hold.reference by [2 cm, 0, 0] in tool over 1 s }
}
";
    let (out, _) = run("rotate", body);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ends = phase_ends("rotate");
    let at = |ph: &str| {
        &ends
            .iter()
            .find(|e| e.0 == ph)
            .unwrap_or_else(|| panic!("no phase {ph}"))
            .1
    };
    let (home, turn, tool) = (at("home"), at("turn"), at("tool"));
    // Baxter starts at all zeros, where e0, w0 and w2 turn about the same axis, the gripper's
    // own z: the rotation reached about it is the sum of their changes.
    let turned: f64 = ["q.left_e0", "q.left_w0", "q.left_w2"]
        .iter()
        .map(|j| turn[*j] - home[*j])
        .sum::<f64>()
        .to_degrees();
    let p = |r: &std::collections::HashMap<String, f64>, pre: &str| {
        nalgebra::Vector3::new(
            r[&format!("{pre}x")],
            r[&format!("{pre}y")],
            r[&format!("{pre}z")],
        )
    };
    let drift = (p(turn, "left.") - p(home, "left.")).norm();
    eprintln!(
        "rotation reached {turned:.2} deg of 30; tip moved {:.2} mm",
        drift * 1e3
    );
    assert!((turned - 30.0).abs() < 2.0, "rotation reached {turned} deg");
    assert!(
        drift < 2e-3,
        "the tip moved {drift} m while turning in place"
    );
    // `by [2 cm, 0, 0] in tool`: 2 cm along the turned gripper's x, which is not the base x.
    let dref = p(tool, "left.x0.") - p(turn, "left.x0.");
    let dtip = p(tool, "left.") - p(turn, "left.");
    eprintln!("in tool: reference moved {dref:?}, tip moved {dtip:?}");
    assert!((dref.norm() - 0.02).abs() < 1e-6, "{dref:?}");
    assert!(
        dref.x.abs() < 0.015,
        "the offset went along the base x: {dref:?}"
    );
    assert!(
        (dtip - dref).norm() < 3e-3,
        "the tip did not follow: {dtip:?} vs {dref:?}"
    );
}

#[test]
fn issue_14_spiral_and_lissajous_trace_their_figures() {
    let body = "task t {
    phase home for 1 s {
        add hold
        retune hold {
            stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
            damping diag(50 Ns/m, 50 Ns/m, 50 Ns/m, 1 Nms/rad, 1 Nms/rad, 1 Nms/rad)
        } over 0.5 s
    }
    phase search for 6.5 s { spiral hold.reference radius 2 cm turns 3 over 6 s in plane yz }
    phase figure for 4 s {
        lissajous hold.reference amplitude [2 cm, 1 cm] at [0.5 Hz, 1 Hz] in plane yz
    }
}
";
    let (out, _) = run("patterns", body);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trace = std::fs::read_to_string(
        std::env::temp_dir()
            .join(format!("imp-lang-{}-patterns", std::process::id()))
            .join("report/trace.csv"),
    )
    .expect("trace.csv");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let c = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let (y, z, ry, rz) = (c("left.y"), c("left.z"), c("left.x0.y"), c("left.x0.z"));
    let rows: Vec<(String, [f64; 4])> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |i: usize| f[i].parse::<f64>().unwrap_or(f64::NAN);
            (f[1].to_string(), [v(y), v(z), v(ry), v(rz)])
        })
        .collect();
    let of = |ph: &str| {
        rows.iter()
            .filter(|r| r.0 == ph)
            .map(|r| r.1)
            .collect::<Vec<_>>()
    };
    let (home, search, figure) = (of("home"), of("search"), of("figure"));
    let c = *home.last().expect("home rows");
    // Distance in the y-z plane of the reference (k = 2) or the tip (k = 0) from where each was
    // when the pattern began.
    let r = |row: &[f64; 4], k: usize| {
        ((row[k] - c[k]).powi(2) + (row[k + 1] - c[k + 1]).powi(2)).sqrt()
    };
    // The trace has a row every 10 ms: half-way through the 6 s spiral is row 300.
    let (half, end) = (search[300], *search.last().expect("search rows"));
    eprintln!(
        "spiral: reference radius {:.4} m half-way, {:.4} m at the end; tip {:.4} m, {:.4} m",
        r(&half, 2),
        r(&end, 2),
        r(&half, 0),
        r(&end, 0)
    );
    assert!(
        (r(&half, 2) - 0.01).abs() < 2e-4,
        "an Archimedean spiral is half-way out at half time"
    );
    assert!(
        (r(&end, 2) - 0.02).abs() < 1e-4,
        "reference radius at the end"
    );
    let tip_max = search.iter().map(|row| r(row, 0)).fold(0.0, f64::max);
    assert!(
        tip_max > 0.015 && tip_max < 0.025,
        "the tip's largest radius {tip_max}"
    );
    // The Lissajous figure: half the peak-to-peak travel along y and z, of the reference and
    // of the tip.
    let amp = |k: usize| {
        let (lo, hi) = figure.iter().fold((f64::MAX, f64::MIN), |(lo, hi), row| {
            (lo.min(row[k]), hi.max(row[k]))
        });
        (hi - lo) / 2.0
    };
    eprintln!(
        "lissajous: reference amplitude {:.4} m along y, {:.4} m along z; tip {:.4} m, {:.4} m (of 0.02, 0.01)",
        amp(2),
        amp(3),
        amp(0),
        amp(1)
    );
    assert!((amp(2) - 0.02).abs() < 2e-4 && (amp(3) - 0.01).abs() < 2e-4);
    // The hand, at Baxter's stretched-out zero pose, follows along z and only partly along y.
    assert!(
        (amp(1) - 0.01).abs() < 3e-3,
        "tip amplitude along z {}",
        amp(1)
    );
    assert!(amp(0) > 0.005, "tip amplitude along y {}", amp(0));
}

#[test]
fn issue_14_oscillation_fades_out_to_its_centre_when_its_phase_ends() {
    // The phase ends 2.125 s in: the oscillation is then 2.1 cm off centre and moving.
    let body = "task t {
    phase home for 1 s { add hold }
    phase wave for 2.125 s {
        oscillate hold.reference amplitude 3 cm at 1 Hz along [0, 1, 0] ramp 0.5 s
    }
    phase rest for 1.5 s { }
}
";
    let (out, _) = run("fade", body);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ends = phase_ends("fade");
    let trace = std::fs::read_to_string(
        std::env::temp_dir()
            .join(format!("imp-lang-{}-fade", std::process::id()))
            .join("report/trace.csv"),
    )
    .expect("trace.csv");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "left.x0.y")
        .expect("left.x0.y");
    let rows: Vec<(f64, String, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap_or(f64::NAN),
                f[1].to_string(),
                f[col].parse().unwrap_or(f64::NAN),
            )
        })
        .collect();
    let centre = ends.iter().find(|e| e.0 == "home").expect("home").1["left.x0.y"];
    let wave_end = ends.iter().find(|e| e.0 == "wave").expect("wave").1["left.x0.y"] - centre;
    let rest: Vec<&(f64, String, f64)> = rows.iter().filter(|r| r.1 == "rest").collect();
    let first = rest.first().expect("rest rows").2 - centre;
    // 0.6 s into `rest` (past the 0.5 s ramp) and at its end.
    let after_ramp = rest
        .iter()
        .find(|r| r.0 >= rest[0].0 + 0.6)
        .map_or(f64::NAN, |r| r.2 - centre);
    let last = rest.last().expect("rest rows").2 - centre;
    // The largest step between rows (10 ms apart) in `rest`: no jump.
    let step = rest
        .windows(2)
        .map(|w| (w[1].2 - w[0].2).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "fade: {wave_end:.4} m off centre when `wave` ends, {first:.4} m at the start of `rest`, {after_ramp:.5} m after the ramp, {last:.5} m at the end; largest 10 ms step {step:.4} m"
    );
    assert!(
        wave_end.abs() > 0.015,
        "the wave should end off centre: {wave_end}"
    );
    assert!(
        (first - wave_end).abs() < 3e-3,
        "the reference jumped at the phase change"
    );
    assert!(
        after_ramp.abs() < 1e-6 && last.abs() < 1e-6,
        "not back at the centre"
    );
    assert!(step < 3e-3, "a step of {step} m in 10 ms");
}

#[test]
fn issue_14_joint_through_passes_its_waypoints_without_stopping() {
    // e1 through 0.5, 1.0 and 0.2 rad over 3 s: 1 s per leg. A path that stopped at each
    // waypoint would have the joint at rest 1 s in; the blended path is at full speed there.
    let body = "element posture = joint(left) {
    stiffness [60, 60, 60, 60, 5, 5, 5] Nm/rad
    damping [10, 10, 10, 10, 0.5, 0.5, 0.5] Nms/rad
    reference start
}
task t {
    phase home for 0.5 s { add posture }
    phase wave for 3.5 s {
        move posture.reference through [[0, 0, 0, 0.5, 0, 0, 0] rad, [0, 0, 0, 1.0, 0, 0, 0] rad, [0, 0, 0, 0.2, 0, 0, 0] rad] over 3 s
    }
}
";
    let (out, _) = run("joint_through", body);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trace = std::fs::read_to_string(
        std::env::temp_dir()
            .join(format!("imp-lang-{}-joint_through", std::process::id()))
            .join("report/trace.csv"),
    )
    .expect("trace.csv");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let (cq, cv) = (
        header
            .iter()
            .position(|h| *h == "q.left_e1")
            .expect("q.left_e1"),
        header
            .iter()
            .position(|h| *h == "qd.left_e1")
            .expect("qd.left_e1"),
    );
    let rows: Vec<[f64; 3]> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |i: usize| f[i].parse::<f64>().unwrap_or(f64::NAN);
            [v(0), v(cq), v(cv)]
        })
        .collect();
    let at = |t: f64| {
        rows.iter()
            .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
            .copied()
            .expect("rows")
    };
    let first_leg_peak = rows
        .iter()
        .filter(|r| r[0] >= 0.5 && r[0] <= 1.5)
        .map(|r| r[2])
        .fold(0.0, f64::max);
    let w1 = at(1.5);
    let end = at(4.0);
    eprintln!(
        "joint through: e1 {:.3} rad at {:.3} rad/s at the first waypoint's time (first leg's peak {first_leg_peak:.3} rad/s); {:.3} rad at the end",
        w1[1], w1[2], end[1]
    );
    assert!(
        w1[2] > 0.7 * first_leg_peak,
        "the joint slowed down at the waypoint"
    );
    assert!(
        w1[1] > 0.3 && w1[1] < 0.6,
        "not near the first waypoint: {}",
        w1[1]
    );
    let top = rows.iter().map(|r| r[1]).fold(f64::MIN, f64::max);
    assert!(
        top > 0.9 && top < 1.1,
        "the second waypoint was not reached: {top}"
    );
    assert!(
        (end[1] - 0.2).abs() < 0.05 && end[2].abs() < 0.05,
        "end {end:?}"
    );
}

/// Every row of a run's trace in `imp-lang-PID-NAME`: its phase and its numeric columns by name.
fn trace_rows(name: &str) -> Vec<(String, std::collections::HashMap<String, f64>)> {
    let trace = std::fs::read_to_string(
        std::env::temp_dir()
            .join(format!("imp-lang-{}-{name}", std::process::id()))
            .join("report/trace.csv"),
    )
    .expect("trace.csv");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let row = header
                .iter()
                .zip(&f)
                .map(|(h, v)| (h.to_string(), v.parse::<f64>().unwrap_or(f64::NAN)))
                .collect();
            (f[1].to_string(), row)
        })
        .collect()
}

#[test]
fn issue_14_joint_position_probe_reads_the_joint_and_ends_a_phase() {
    // A joint spring bends the elbow from 0.0 to 1.0 rad; the phase ends when the probe (and an
    // inline joint_position) says the elbow has passed 0.6 rad, long before the move ends.
    let body = "element joints = joint(left) {
    stiffness 60 Nm/rad
    damping 8 Nms/rad
    reference start
}
probe elbow = joint_position(left, \"left_e1\")
task t {
    phase hold for 0.3 s { add joints }
    phase bend until elbow > 0.6 rad and joint_position(left, \"left_e1\") >= 0.6 rad timeout 5 s {
        move joints.reference to [0, 0, 0, 1.0, 0, 0, 0] rad over 3 s
    }
    phase rest for 0.2 s {}
}
";
    let (out, summary) = run("joint-position", body);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary.expect("summary");
    let phases = &s["phases"];
    assert_eq!(phases[1]["name"], "bend");
    assert_eq!(phases[1]["ended_by"], "condition", "{phases}");
    let rows = trace_rows("joint-position");
    // The probe is the joint's coordinate at every tick.
    for (_, r) in &rows {
        assert_eq!(r["probe.elbow"], r["q.left_e1"], "{r:?}");
    }
    // Per tick (the summary): `bend` holds the reading that ended it, just past the threshold
    // (the elbow moves about 0.5 mrad a tick), and `rest` starts past it.
    let stats = &s["probes"]["elbow"]["per_phase"];
    let bend_max = stats["bend"]["max"].as_f64().expect("bend max");
    let rest_min = stats["rest"]["min"].as_f64().expect("rest min");
    assert!(bend_max > 0.6 && bend_max < 0.602, "bend max {bend_max}");
    assert!(
        rest_min > 0.6 && rest_min >= bend_max,
        "rest min {rest_min}"
    );
    let start = stats["bend"]["min"].as_f64().expect("bend min");
    assert!(start.abs() < 0.05, "the elbow started bent: {start}");
    let end = phases[1]["end_s"].as_f64().expect("end");
    assert!(
        end < 3.0,
        "the phase should end before the 3 s move does: {end}"
    );
}
