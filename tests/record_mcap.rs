//! `imp run --record FILE.mcap` (issue 16): the file read back by two independent readers in
//! Python (PyPI `mcap` with `mcap-ros2-support`, and `rosbags`), every message decoded, joint
//! positions against trace.csv, /tf against `imp analyze`, phases against summary.json, a
//! Ctrl-C'd run and an unwritable path.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

use serde_json::{Value, json};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn imp() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    c.current_dir(root());
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-record-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IMP_PYTHON") {
        return PathBuf::from(p);
    }
    let p = root().join(".venv/bin/python");
    assert!(
        p.exists(),
        "Python venv not found at {}; run `bash scripts/setup.sh` (or set IMP_PYTHON)",
        p.display()
    );
    p
}

/// Runs tests/peers/mcap_read.py on the JSON request `req` and returns its JSON answer.
fn mcap_read(req: Value) -> Value {
    use std::io::Write;
    let mut child = Command::new(python())
        .arg(root().join("tests/peers/mcap_read.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the Python peer runs (bash scripts/setup.sh)");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(req.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "mcap_read.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Reads `file` with tests/peers/mcap_read.py (both readers); `samples` tip poses composed
/// from /tf between `base` and `tip`.
fn read_back(file: &Path, base: &str, tip: &str, samples: usize) -> Value {
    mcap_read(json!({"path": file, "base": base, "tip": tip, "samples": samples}))
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

const SCRIPT: &str = r#"robot baxter = urdf("package://hpp-baxter/urdf/baxter.urdf") {
    arm left = chain(base -> left_gripper)
    rate 1 kHz
    armature left  = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2
}
element hold = cartesian(left) {
    stiffness diag(300 N/m, 300 N/m, 300 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
    damping   diag(20 Ns/m, 20 Ns/m, 20 Ns/m, 0.3 Nms/rad, 0.3 Nms/rad, 0.3 Nms/rad)
    reference start
}
probe z = tip_position(left).z
probe effort = joint_torque(left)
task t {
    phase settle for 0.25 s { add hold }
    phase reach for 0.4 s {
        move hold.reference by [0.05 m, 0, 0] over 0.4 s
        capture z_reached = z
    }
    phase back for 0.3 s {
        capture out = tip_pose(left) at start
        move hold.reference by [-0.05 m, 0, 0] over 0.3 s
    }
}
"#;

/// Every topic both readers saw, with the same counts, schemas in `ros2msg` and CDR messages.
fn check_readers(got: &Value) {
    let m = &got["mcap"];
    assert_eq!(m["profile"], "ros2");
    let mt = m["topics"].as_object().unwrap();
    let rt = got["rosbags"]["topics"].as_object().unwrap();
    assert_eq!(
        mt.keys().collect::<Vec<_>>(),
        rt.keys().collect::<Vec<_>>(),
        "both readers see the same topics"
    );
    for (topic, t) in mt {
        assert_eq!(t["schema_encoding"], "ros2msg", "{topic}");
        assert_eq!(t["message_encoding"], "cdr", "{topic}");
        assert_eq!(t["count"], rt[topic]["count"], "{topic}: message counts");
        assert_eq!(t["schema"], rt[topic]["type"], "{topic}: type");
    }
    for (topic, ty) in [
        ("/joint_states", "sensor_msgs/msg/JointState"),
        ("/imp/torque", "sensor_msgs/msg/JointState"),
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/tf_static", "tf2_msgs/msg/TFMessage"),
        ("/imp/phase", "std_msgs/msg/String"),
        ("/robot_description", "std_msgs/msg/String"),
    ] {
        assert_eq!(mt[topic]["schema"], ty, "{topic}");
    }
    assert_eq!(mt["/robot_description"]["count"], 1);
    assert_eq!(mt["/robot_description"]["latched"], true);
    assert_eq!(mt["/tf_static"]["latched"], true);
    assert!(m["robot_description_len"].as_u64().unwrap() > 1000);
}

/// The tip pose `imp analyze` gives at `q`.
fn analyze(urdf: &Path, names: &[Value], q: &[Value]) -> (Vec<f64>, Vec<f64>) {
    let joints: Vec<&str> = names.iter().map(|n| n.as_str().unwrap()).collect();
    let qs: Vec<String> = q
        .iter()
        .map(|v| format!("{:e}", v.as_f64().unwrap()))
        .collect();
    let out = imp()
        .args([
            "analyze",
            "--tip",
            "left_gripper",
            "--base",
            "base",
            "--format",
            "json",
        ])
        .arg("--urdf")
        .arg(urdf)
        .arg("--joints")
        .arg(joints.join(","))
        .arg("--q")
        .arg(qs.join(","))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = |k: &str| -> Vec<f64> {
        j[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    (v("x"), v("quat_xyzw"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn issue_16_record_reads_back_in_mcap_and_rosbags_and_matches_the_run() {
    let dir = tmp("sim");
    let script = dir.join("reach.imp");
    std::fs::write(&script, SCRIPT).unwrap();
    let urdf = robots::hpp_baxter_urdf();
    let file = dir.join("run.mcap");
    let report = dir.join("report");
    let out = imp()
        .arg("run")
        .arg(&script)
        .args(["--quiet", "--decimate", "5", "--urdf"])
        .arg(&urdf)
        .arg("--record")
        .arg(&file)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = summary(&report);
    let rec = &s["record"];
    assert!(rec["error"].is_null(), "{rec}");
    let got = read_back(&file, "base", "left_gripper", 4);
    check_readers(&got);
    let m = &got["mcap"];
    let topics = &m["topics"];
    assert_eq!(
        topics["/joint_states"]["count"], rec["samples"],
        "one /joint_states per sample handed to the writer"
    );
    for t in [
        "/imp/probe/z",
        "/imp/probe/effort",
        "/imp/tip_wrench/left",
        "/imp/torque",
    ] {
        assert_eq!(topics[t]["count"], rec["samples"], "{t}");
    }
    // The Cartesian element's reference is a TF frame under the arm's base.
    assert_eq!(m["refs"]["imp/hold"]["parent"], "base");
    assert!(m["refs"]["imp/hold"]["count"].as_u64().unwrap() > 100);

    // /joint_states against trace.csv at the same ticks (every 5th).
    let names = m["names"].as_array().unwrap().clone();
    let by_time: HashMap<u64, Vec<f64>> = m["joint_states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r[0].as_u64().unwrap(), floats(&r[1])))
        .collect();
    let trace = std::fs::read_to_string(report.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| {
            let c = format!("q.{}", n.as_str().unwrap());
            header.iter().position(|h| *h == c).unwrap()
        })
        .collect();
    let (mut matched, mut rows) = (0, 0);
    for line in trace.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        let t: f64 = v[0].parse().unwrap();
        rows += 1;
        let Some(q) = by_time.get(&((t * 1e9).round() as u64)) else {
            continue;
        };
        for (k, &c) in cols.iter().enumerate() {
            let want: f64 = v[c].parse().unwrap();
            // Equal but for the last bit, which serde_json's fast float parsing may change.
            let tol = 4.0 * f64::EPSILON * want.abs();
            assert!(
                (q[k] - want).abs() <= tol,
                "q.{} at t = {t}: {} in /joint_states, {want} in trace.csv",
                names[k],
                q[k]
            );
        }
        matched += 1;
    }
    let dropped = rec["dropped"].as_u64().unwrap();
    assert!(rows > 150, "{rows} trace rows");
    assert!(
        matched + dropped as usize >= rows,
        "{matched} of {rows} trace rows in /joint_states ({dropped} dropped)"
    );

    // /tf composed from base to the tip against `imp analyze` at the same q.
    let poses = m["poses"].as_array().unwrap();
    assert!(poses.len() >= 3);
    for p in poses {
        let (x, quat) = analyze(&urdf, &names, p[1].as_array().unwrap());
        let (tx, tq) = (floats(&p[2]), floats(&p[3]));
        for k in 0..3 {
            assert!((tx[k] - x[k]).abs() < 1e-9, "x: tf {tx:?} analyze {x:?}");
        }
        let dot: f64 = (0..4).map(|k| tq[k] * quat[k]).sum();
        let sign = dot.signum();
        for k in 0..4 {
            assert!(
                (tq[k] - sign * quat[k]).abs() < 1e-9,
                "quat: tf {tq:?} analyze {quat:?}"
            );
        }
    }

    // /imp/phase: one message per phase, at the tick it started.
    let (phases, want) = phases_of(&got, &s);
    assert_eq!(phases, want);
    assert_eq!(want.len(), 3);
    // /imp/captures: each capture as summary.json lists it, at the tick it was taken.
    let recorded: Vec<&Value> = got["mcap"]["captures"]
        .as_array()
        .expect("captures recorded")
        .iter()
        .map(|c| &c[1])
        .collect();
    let listed = s["captures"].as_array().expect("captures in the summary");
    assert_eq!(recorded.len(), 2, "{recorded:?}");
    for (r, l) in recorded.iter().zip(listed) {
        assert_eq!(r["name"], l["name"]);
        assert_eq!(r["phase"], l["phase"]);
        for k in ["t_s", "value"] {
            assert_eq!(r[k], l[k], "{k} of {}", l["name"]);
        }
        if let Some(p) = l["position_m"].as_array() {
            assert_eq!(r["position_m"].as_array(), Some(p));
            assert_eq!(r["orientation_xyzw"], l["orientation_xyzw"]);
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_16_ctrl_c_still_closes_a_valid_file() {
    let dir = tmp("sigint");
    let file = dir.join("run.mcap");
    let report = dir.join("report");
    let child = imp()
        .args([
            "run",
            "tasks/hello.imp",
            "--quiet",
            "--realtime",
            "--record",
        ])
        .arg(&file)
        .arg("--report")
        .arg(&report)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let rows = std::fs::read_to_string(report.join("trace.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if rows > 60 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the run did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let s = summary(&report);
    assert_eq!(s["safety"]["reason"], "interrupted by Ctrl-C");
    let got = read_back(&file, "base", "left_gripper", 2);
    check_readers(&got);
    let phases = got["mcap"]["phases"].as_array().unwrap();
    let names: Vec<&str> = phases.iter().map(|p| p[1].as_str().unwrap()).collect();
    assert_eq!(names, ["hold", "safe-stop"]);
    // Every tick is recorded (no --decimate), through the end of the safe stop.
    let n = got["mcap"]["topics"]["/joint_states"]["count"]
        .as_u64()
        .unwrap();
    assert_eq!(n, s["record"]["samples"].as_u64().unwrap());
    assert_eq!(
        n + s["record"]["dropped"].as_u64().unwrap(),
        s["ticks"].as_u64().unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_16_a_full_disk_leaves_the_file_readable_up_to_its_last_chunk() {
    // A 2 MB tmpfs in a private mount namespace (root, as the ROS 2 tests' netns need) fills
    // about a second into the run: the run goes on, the summary names the error, and the file
    // reads back, every message decoded, up to the cut.
    let dir = tmp("disk-full");
    let disk = dir.join("disk");
    std::fs::create_dir_all(&disk).unwrap();
    let report = dir.join("report");
    let copy = dir.join("run.mcap");
    let script = format!(
        "mount -t tmpfs -o size=2m tmpfs '{d}' || exit 77; \
         '{imp}' run tasks/hello.imp --quiet --record '{d}/run.mcap' --report '{r}'; rc=$?; \
         cp '{d}/run.mcap' '{c}'; umount '{d}'; exit $rc",
        d = disk.display(),
        imp = env!("CARGO_BIN_EXE_imp"),
        r = report.display(),
        c = copy.display()
    );
    let mut c = Command::new("unshare");
    robots::apply_env(&mut c);
    let out = c
        .current_dir(root())
        .args(["--mount", "--propagation", "private", "sh", "-c", &script])
        .output()
        .expect("unshare runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        out.status.code(),
        Some(77),
        "cannot mount a tmpfs here: {stderr}"
    );
    assert_eq!(out.status.code(), Some(0), "the run must go on: {stderr}");
    let s = summary(&report);
    let error = s["record"]["error"].as_str().unwrap_or_default();
    assert!(error.contains("No space left"), "summary: {}", s["record"]);
    let size = std::fs::metadata(&copy).unwrap().len();
    assert!(size > 1_000_000 && size <= 2 * 1024 * 1024, "{size} bytes");
    let v = mcap_read(json!({"path": copy, "truncated": true}));
    let t = &v["truncated"];
    eprintln!("disk full: {size} bytes, {}, read back: {t}", s["record"]);
    // Cut short (no footer), but every message before the cut decodes, in order.
    assert!(t["error"].is_string(), "{t}");
    let js = t["topics"]["/joint_states"].as_u64().unwrap_or(0);
    let ticks = s["ticks"].as_u64().unwrap();
    assert!(js > 100 && js < ticks, "{js} of {ticks} joint states: {t}");
    assert_eq!(t["monotonic"], true);
    assert!(t["topics"]["/robot_description"].as_u64() == Some(1), "{t}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_16_unwritable_record_path_fails_before_the_run() {
    let dir = tmp("unwritable");
    let report = dir.join("report");
    let out = imp()
        .args(["run", "tasks/hello.imp", "--quiet", "--record"])
        .arg(dir.join("no/such/folder/run.mcap"))
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::record-io"), "{stderr}");
    assert!(stderr.contains("writable folder"), "help line: {stderr}");
    assert!(!report.exists(), "nothing ran, so no report was written");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_16_recording_a_tick_allocates_nothing() {
    use imp::runtime::record::{PhaseCode, RecordOptions, Recorder, fill_state};
    let dir = tmp("alloc");
    let options = imp::pipeline::LoadOptions {
        urdf: Some(robots::hpp_baxter_urdf()),
        packages: robots::package_path(),
        ..Default::default()
    };
    let script = dir.join("reach.imp");
    std::fs::write(&script, SCRIPT).unwrap();
    let loaded = imp::pipeline::load(&script, &options).unwrap();
    let (schedule, model) = (&loaded.schedule, &loaded.model);
    let (sd, mut cdata) = schedule.make_data().unwrap();
    let opts = RecordOptions {
        path: dir.join("alloc.mcap"),
        decimate: 1,
        urdf: None,
    };
    let mut rec = Recorder::start(&opts, schedule, model).unwrap();
    let probes = vec![0.5; schedule.probes.len()];
    // A first push outside the count: the writer thread's first wake-up.
    rec.push(PhaseCode::Phase(0), |s, l| {
        fill_state(s, l, 0.0, schedule, &cdata, &sd, &probes)
    });
    let mut pushed = 0;
    let n = counting_alloc::count_allocs(|| {
        for k in 1..=500u64 {
            cdata.q[0] = 0.001 * k as f64;
            let t = k as f64 * 1e-3;
            let phase = PhaseCode::Phase(usize::from(k > 250));
            if rec.wants(k, phase) {
                rec.push(phase, |s, l| {
                    fill_state(s, l, t, schedule, &cdata, &sd, &probes);
                    s.wrenches.iter_mut().for_each(|w| *w = Some([1.0; 6]));
                });
                pushed += 1;
            }
        }
    });
    assert_eq!(pushed, 500);
    assert_eq!(n, 0, "recording {pushed} ticks allocated {n} times");
    let summary = rec.finish();
    assert_eq!(summary.samples + summary.dropped, 501);
    assert!(summary.error.is_none(), "{summary:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Phases as (start in ns, name) pairs.
type Phases = Vec<(u64, String)>;

/// The phases of `/imp/phase` and of summary.json.
fn phases_of(got: &Value, s: &Value) -> (Phases, Phases) {
    let recorded = got["mcap"]["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r[0].as_u64().unwrap(), r[1].as_str().unwrap().to_string()))
        .collect();
    let summary = s["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let t = p["start_s"].as_f64().unwrap();
            (
                (t * 1e9).round() as u64,
                p["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    (recorded, summary)
}

#[test]
fn issue_16_record_on_the_ros2_backend() {
    use std::time::Duration;
    let name = "issue_16_record_on_the_ros2_backend";
    if ros2_support::reexec_in_netns(name, Duration::from_secs(180)) {
        return;
    }
    let dir = tmp("ros2");
    let script = "tests/fixtures/ros2_step.imp";
    let log = dir.join("sim-serve.log");
    let mut serve = imp()
        .args([
            "sim-serve",
            "--loopback-only",
            "--domain",
            "67",
            "--duration",
            "120",
        ])
        .args(["--commands", "baxter", "--scene", script])
        .env_remove("ROS_DOMAIN_ID")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let ready = ros2_support::wait_until(Duration::from_secs(30), || {
        std::fs::read_to_string(&log).is_ok_and(|s| s.contains("Ctrl-C stops"))
    });
    assert!(
        ready,
        "{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    let file = dir.join("run.mcap");
    let report = dir.join("report");
    let out = imp()
        .args([
            "run",
            script,
            "--backend",
            "ros2",
            "--quiet",
            "--loopback-only",
        ])
        .args([
            "--domain",
            "67",
            "--commands",
            "baxter",
            "--max-time",
            "1.0",
        ])
        .args([
            "--watchdog-ms",
            "150",
            "--max-state-age-ms",
            "150",
            "--record",
        ])
        .arg(&file)
        .arg("--report")
        .arg(&report)
        .env_remove("ROS_DOMAIN_ID")
        .output()
        .unwrap();
    let _ = serve.kill();
    let _ = serve.wait();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = summary(&report);
    assert_eq!(s["backend"], "ros2");
    let got = read_back(&file, "base", "left_gripper", 2);
    check_readers(&got);
    let topics = &got["mcap"]["topics"];
    assert_eq!(topics["/joint_states"]["count"], s["record"]["samples"]);
    // About one per ms of the 1 s run; fewer when a loaded machine makes ticks late.
    assert!(s["record"]["samples"].as_u64().unwrap() > 100, "{s}");
    let (recorded, want) = phases_of(&got, &s);
    assert_eq!(recorded, want);
    assert_eq!(want.len(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_27_imp_phase_names_each_branch_s_phase() {
    let dir = tmp("branches");
    let script = dir.join("two.imp");
    std::fs::write(
        &script,
        r#"robot baxter = urdf("package://hpp-baxter/urdf/baxter.urdf") {
    arm left = chain(base -> left_gripper)
    arm right = chain(base -> right_gripper)
    rate 1 kHz
}
let k = diag(300 N/m, 300 N/m, 300 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
let b = diag(20 Ns/m, 20 Ns/m, 20 Ns/m, 0.3 Nms/rad, 0.3 Nms/rad, 0.3 Nms/rad)
element hold_l = cartesian(left) { stiffness k  damping b  reference start }
element hold_r = cartesian(right) { stiffness k  damping b  reference start }
task two {
    phase settle for 0.2 s { add hold_l, hold_r }
    parallel {
        branch l { phase up_l for 0.2 s { move hold_l.reference by [0, 0, 1 cm] over 0.2 s }  phase wait_l for 0.1 s {} }
        branch r { phase up_r for 0.5 s { move hold_r.reference by [0, 0, 1 cm] over 0.5 s } }
    }
    phase rest for 0.1 s {}
}
"#,
    )
    .unwrap();
    let file = dir.join("run.mcap");
    let out = imp()
        .arg("run")
        .arg(&script)
        .args(["--quiet", "--decimate", "50", "--urdf"])
        .arg(robots::hpp_baxter_urdf())
        .arg("--record")
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got = read_back(&file, "base", "left_gripper", 1);
    let phases: Vec<(f64, String)> = got["mcap"]["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let t = r[0].as_u64().unwrap() as f64 * 1e-9;
            ((t * 1e3).round() / 1e3, r[1].as_str().unwrap().to_string())
        })
        .collect();
    let want = [
        (0.0, "settle"),
        (0.2, "l:up_l r:up_r"),
        (0.4, "l:wait_l r:up_r"),
        (0.5, "r:up_r"),
        (0.7, "rest"),
    ];
    let want: Vec<(f64, String)> = want.iter().map(|(t, s)| (*t, s.to_string())).collect();
    assert_eq!(phases, want);
    std::fs::remove_dir_all(&dir).ok();
}
