//! `imp sweep` on a short Panda press (tests/fixtures/sweep_press.imp, about 1 s of task time):
//! each row's `imp run` command reproduces its figures exactly, the rows do not depend on the
//! thread count, `--resume` runs only the missing runs, bad flags are errors before any run,
//! `--max-time` and `--run-timeout` are rows with their reason, and the Wilson intervals match
//! a hand computation.

#[path = "support/robots.rs"]
mod robots;

use imp::pipeline::LoadOptions;
use imp::sweep::row::{self, CIRCUMSTANCES, Row};
use imp::sweep::{Sweep, SweepArgs, shell_words};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const SCRIPT: &str = "tests/fixtures/sweep_press.imp";

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn imp(args: &[&str]) -> Output {
    robots::apply_env(&mut Command::new(env!("CARGO_BIN_EXE_imp")))
        .current_dir(ROOT)
        .args(args)
        .output()
        .expect("imp runs")
}

/// `imp sweep SCRIPT --out DIR ARGS --quiet`, which must succeed.
fn sweep(out: &Path, args: &[&str]) -> Vec<Row> {
    let o = out.to_str().unwrap();
    let mut all = vec!["sweep", SCRIPT, "--out", o, "--quiet"];
    all.extend_from_slice(args);
    let r = imp(&all);
    assert!(
        r.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    row::read(&out.join("runs.csv")).unwrap().1
}

/// The rows without their circumstances (wall time, host).
fn figures(rows: &[Row]) -> Vec<Row> {
    rows.iter()
        .map(|r| {
            let mut r = r.clone();
            for c in CIRCUMSTANCES {
                r.fields.remove(c);
            }
            r
        })
        .collect()
}

/// The number at `path` in pretty-printed JSON `text`, read with Rust's exact float parser
/// (serde_json's own may miss the last bit): each key is the first after the one before.
fn raw_number(text: &str, path: &[&str]) -> f64 {
    let mut pos = 0;
    for key in path {
        let pat = format!("\"{key}\":");
        pos += text[pos..]
            .find(&pat)
            .unwrap_or_else(|| panic!("no {path:?}"))
            + pat.len();
    }
    let rest = text[pos..].trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    rest[..end].parse().unwrap()
}

const GRID: &str = "table_z=0.15 m..0.2 m step 5 cm";
const VARY: &str = "k_press ~ normal(800 N/m, 300 N/m)";

#[test]
fn a_rows_command_reproduces_it_exactly_and_threads_change_nothing() {
    let (a, b) = (tmp("det-a"), tmp("det-b"));
    let args = ["--grid", GRID, "--vary", VARY, "--runs", "2", "--seed", "5"];
    let jobs2 = sweep(&a, &[&args[..], &["--jobs", "2"]].concat());
    let jobs1 = sweep(&b, &[&args[..], &["--jobs", "1"]].concat());
    assert_eq!(jobs2.len(), 4);
    assert_eq!(figures(&jobs2), figures(&jobs1));
    let outcomes: Vec<&str> = jobs2.iter().map(|r| r.get("outcome")).collect();
    // The table at 15 cm is out of the hand's reach, at 20 cm it is not.
    assert_eq!(outcomes, ["failed", "failed", "succeeded", "succeeded"]);
    for r in [&jobs2[0], &jobs2[3]] {
        let words = shell_words(r.get("command"));
        assert_eq!(&words[..2], ["imp", "run"]);
        let report = tmp(&format!("det-run-{}", r.get("index")));
        let rep = report.to_str().unwrap();
        let mut args: Vec<&str> = words[1..].iter().map(String::as_str).collect();
        args.extend(["--quiet", "--report", rep]);
        imp(&args);
        let text = std::fs::read_to_string(report.join("summary.json")).unwrap();
        let s: Value = serde_json::from_str(&text).unwrap();
        let mut compared = 0;
        for (probe, ps) in s["probes"].as_object().unwrap() {
            for (phase, st) in ps["per_phase"].as_object().unwrap() {
                for k in ["mean", "min", "max"] {
                    let cell: f64 = r.get(&format!("{probe}.{phase}.{k}")).parse().unwrap();
                    let exact = raw_number(&text, &["probes", probe, "per_phase", phase, k]);
                    assert_eq!(cell.to_bits(), exact.to_bits(), "{probe}.{phase}.{k}");
                    assert!((exact - st[k].as_f64().unwrap()).abs() <= exact.abs() * 1e-15);
                    compared += 1;
                }
            }
        }
        assert!(compared >= 6, "{compared}");
        for p in s["phases"].as_array().unwrap() {
            let name = p["name"].as_str().unwrap();
            let d = p["end_s"].as_f64().unwrap() - p["start_s"].as_f64().unwrap();
            assert_eq!(
                r.get(&format!("{name}.duration_s")).parse::<f64>().unwrap(),
                d
            );
            assert_eq!(
                r.get(&format!("{name}.ended_by")),
                p["ended_by"].as_str().unwrap_or("")
            );
        }
        let status = s["outcome"]["status"].as_str().unwrap();
        assert_eq!(r.get("outcome"), status);
        if status == "succeeded" {
            let h = s["captures"][0]["value"].as_f64().unwrap();
            assert_eq!(r.get("capture.h").parse::<f64>().unwrap(), h);
        }
        let _ = std::fs::remove_dir_all(&report);
    }
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn resume_runs_only_the_missing_runs_and_a_used_folder_is_refused() {
    let out = tmp("resume");
    let args = [
        "--vary",
        VARY,
        "--runs",
        "4",
        "--seed",
        "2",
        "--max-time",
        "0.3",
    ];
    let full = sweep(&out, &args);
    assert_eq!(full.len(), 4);
    assert!(
        full.iter().all(|r| r.get("outcome") == "max-time"),
        "{full:?}"
    );
    // Keep rows 1 and 3, and a row a kill cut short.
    let csv = out.join("runs.csv");
    let (header, _) = row::read(&csv).unwrap();
    row::write(&csv, &header, &[full[1].clone(), full[3].clone()]).unwrap();
    std::fs::write(&csv, std::fs::read_to_string(&csv).unwrap() + "0,0,123").unwrap();
    let mut again = vec!["sweep", SCRIPT, "--out", out.to_str().unwrap(), "--quiet"];
    again.extend(args);
    let r = imp(&again);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("imp::sweep-out"));
    let resumed = sweep(&out, &[&args[..], &["--resume"]].concat());
    assert_eq!(figures(&resumed), figures(&full));
    // The kept rows were not run again: their wall times are the first sweep's.
    assert_eq!(resumed[1].get("wall_s"), full[1].get("wall_s"));
    assert_eq!(resumed[3].get("wall_s"), full[3].get("wall_s"));
    // Another request in the same folder is refused, even with --resume.
    let r = imp(&[
        "sweep",
        SCRIPT,
        "--out",
        out.to_str().unwrap(),
        "--runs",
        "5",
        "--resume",
        "--quiet",
    ]);
    assert!(String::from_utf8_lossy(&r.stderr).contains("holds another sweep"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_run_timeout_is_a_row_with_its_reason() {
    let out = tmp("timeout");
    let rows = sweep(
        &out,
        &["--runs", "2", "--run-timeout", "0.05", "--jobs", "1"],
    );
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r.get("outcome"), "run-timeout", "{r:?}");
        assert!(r.get("message").contains("--run-timeout"));
    }
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["overall"]["succeeded"], 0);
    assert_eq!(s["failures"][0]["count"], 2);
    let _ = std::fs::remove_dir_all(&out);
}

/// The hand formula of the Wilson score interval at z = 1.96.
fn wilson(k: f64, n: f64) -> [f64; 2] {
    let z = 1.959_963_984_540_054_f64;
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z / d * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    [c - h, c + h]
}

#[test]
fn summary_rates_and_intervals_match_the_rows_and_a_hand_computation() {
    let out = tmp("wilson");
    let rows = sweep(
        &out,
        &[
            "--grid",
            "table_z=0.1 m, 0.2 m, 0.25 m",
            "--runs",
            "1",
            "--seed",
            "1",
            "--plot",
            "press",
            "--report-worst",
            "2",
            "--rank-by",
            "press.down.max",
        ],
    );
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let k = rows
        .iter()
        .filter(|r| r.get("outcome") == "succeeded")
        .count();
    assert_eq!((k, rows.len()), (2, 3), "{rows:?}");
    let w = &s["overall"]["wilson95"];
    // 2 of 3: p = 0.667, interval 20.8% to 93.9%.
    let [lo, hi] = wilson(2.0, 3.0);
    assert!(
        (lo - 0.2077).abs() < 1e-4 && (hi - 0.9385).abs() < 1e-4,
        "{lo} {hi}"
    );
    assert!((w[0].as_f64().unwrap() - lo).abs() < 1e-12);
    assert!((w[1].as_f64().unwrap() - hi).abs() < 1e-12);
    let cells = s["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 3);
    assert_eq!(cells[0]["succeeded"], 0);
    assert_eq!(cells[0]["params"]["table_z"], 0.1);
    // 0 of 1: 0% to 79.3%.
    assert!((cells[0]["wilson95"][1].as_f64().unwrap() - 0.7935).abs() < 1e-4);
    assert_eq!(s["failed_most_in"]["phase"], "down");
    assert!(out.join("success_vs_table_z.svg").exists());
    assert!(out.join("hist_press.svg").exists());
    // The worst two: the failed run 0, then the success pressing hardest in `down`.
    let hardest = if rows[1].get("press.down.max").parse::<f64>().unwrap()
        >= rows[2].get("press.down.max").parse::<f64>().unwrap()
    {
        1
    } else {
        2
    };
    let mut dirs: Vec<String> = std::fs::read_dir(out.join("worst"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    dirs.sort();
    let mut want = vec!["run-0".to_string(), format!("run-{hardest}")];
    want.sort();
    assert_eq!(dirs, want);
    let text = std::fs::read_to_string(out.join("worst/run-0/summary.json")).unwrap();
    let exact = raw_number(&text, &["probes", "height", "per_phase", "down", "min"]);
    assert_eq!(
        rows[0].get("height.down.min").parse::<f64>().unwrap(),
        exact
    );
    assert!(out.join("worst/run-0/trace.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
}

fn new_sweep(grid: &[&str], vary: &[&str]) -> Result<Sweep, imp::diagnostics::Diagnostic> {
    let args = SweepArgs {
        grid: grid.iter().map(|s| s.to_string()).collect(),
        vary: vary.iter().map(|s| s.to_string()).collect(),
        runs: 3,
        seed: 0,
        max_time: None,
    };
    let load = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    Sweep::new(&Path::new(ROOT).join(SCRIPT), load, &args)
        .map_err(|d| d.into_iter().next().unwrap())
}

#[test]
fn bad_flags_are_errors_before_any_run() {
    let cases: &[(&[&str], &[&str], &str, &str)] = &[
        (
            &["tabel_z=0.1 m..0.2 m step 5 cm"],
            &[],
            "imp::sweep-unknown-param",
            "did you mean `table_z`",
        ),
        (
            &[],
            &["k_pres ~ uniform(1 N/m, 2 N/m)"],
            "imp::sweep-unknown-param",
            "k_press",
        ),
        (
            &[],
            &["k_press ~ lognormal(1 N/m, 2 N/m)"],
            "imp::sweep-bad-spec",
            "no distribution",
        ),
        (
            &[],
            &["k_press ~ uniform(1 N/m)"],
            "imp::sweep-bad-spec",
            "two numbers",
        ),
        (
            &[],
            &["k_press ~ normal(800 N/m, 0 N/m)"],
            "imp::sweep-bad-spec",
            "SIGMA",
        ),
        (
            &[],
            &["k_press = uniform(1 N/m, 2 N/m)"],
            "imp::sweep-bad-spec",
            "~",
        ),
        (
            &["table_z=0.1 N..0.2 N step 0.1 N"],
            &[],
            "imp::sweep-unit",
            "is in N",
        ),
        (
            &["table_z=0.1..0.2 step 0.05"],
            &[],
            "imp::sweep-unit",
            "has no unit",
        ),
        (
            &["table_z=0.2 m..0.1 m step 5 cm"],
            &[],
            "imp::sweep-empty-grid",
            "no value",
        ),
        (
            &["table_z=0.1 m..0.2 m"],
            &[],
            "imp::sweep-bad-spec",
            "step",
        ),
        (
            &["table_z=0.1 m..0.5 m step 0.1 m"],
            &[],
            "imp::param-out-of-bounds",
            "bounds",
        ),
        (
            &["goal=0 m..1 m step 1 m"],
            &[],
            "imp::sweep-bad-spec",
            "goal[0]",
        ),
        (
            &["goal[3]=0 m..1 m step 1 m"],
            &[],
            "imp::sweep-bad-spec",
            "past its end",
        ),
        (
            &["table_z=0.1 m"],
            &["table_z ~ uniform(0.1 m, 0.2 m)"],
            "imp::sweep-bad-spec",
            "twice",
        ),
        (
            &[],
            &["k_press ~ uniform(5000 N/m, 6000 N/m)"],
            "imp::param-out-of-bounds",
            "bounds",
        ),
    ];
    for (grid, vary, code, text) in cases {
        let d = match new_sweep(grid, vary) {
            Ok(_) => panic!("{grid:?} {vary:?} was accepted"),
            Err(d) => d,
        };
        let all = format!("{} {}", d.message, d.help.clone().unwrap_or_default());
        assert_eq!(d.code, *code, "{grid:?} {vary:?}: {all}");
        assert!(all.contains(text), "{grid:?} {vary:?}: {all}");
        assert!(d.help.is_some(), "{d:?}");
    }
    // A vector entry sweeps, keeping the others at their defaults.
    let s = new_sweep(&["goal[2]=0.19 m, 0.2 m"], &[]).unwrap();
    let run = s.plan.run(4).unwrap();
    assert_eq!(
        s.plan.sets(&run),
        [("goal".to_string(), "[0.307, 0, 0.2] m".to_string())]
    );
    // --plot and --rank-by must name a probe or a column.
    let r = imp(&["sweep", SCRIPT, "--out", "/nonexistent/x", "--plot", "pres"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("imp::bad-option") && err.contains("did you mean `press`"),
        "{err}"
    );
    // An --out under a file cannot be made.
    let file = tmp("out-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("sub");
    let r = imp(&["sweep", SCRIPT, "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("imp::sweep-out"));
    let _ = std::fs::remove_file(&file);
}

#[test]
fn ctrl_c_keeps_the_finished_rows_and_resume_runs_the_rest() {
    let out = tmp("ctrl-c");
    let o = out.to_str().unwrap();
    let args = [
        "sweep", SCRIPT, "--out", o, "--quiet", "--runs", "12", "--jobs", "1",
    ];
    let mut child = robots::apply_env(&mut Command::new(env!("CARGO_BIN_EXE_imp")))
        .current_dir(ROOT)
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("runs.csv");
    let t0 = std::time::Instant::now();
    while row::read(&csv).map_or(0, |(_, r)| r.len()) < 2 {
        assert!(t0.elapsed().as_secs() < 120, "no rows came");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let kept = row::read(&csv).unwrap().1;
    assert!((2..12).contains(&kept.len()), "{} rows", kept.len());
    assert!(out.join("summary.json").exists());
    let all = sweep(&out, &["--runs", "12", "--jobs", "1", "--resume"]);
    assert_eq!(all.len(), 12);
    assert!(all.iter().enumerate().all(|(i, r)| r.index() == Some(i)));
    for k in &kept {
        assert!(all.contains(k), "a kept row changed: {k:?}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_cells_runs_share_one_compile_when_nothing_is_drawn() {
    let s = new_sweep(&["table_z=0.1 m, 0.2 m"], &[]).unwrap();
    let load = |i: usize| s.load_run(&s.plan.run(i).unwrap()).unwrap();
    // Runs 0-2 are cell 0, runs 3-5 cell 1.
    assert!(std::sync::Arc::ptr_eq(&load(0), &load(2)));
    assert!(!std::sync::Arc::ptr_eq(&load(0), &load(3)));
    assert_eq!(load(3).schedule.params[0].value, [0.2]);
    let drawn = new_sweep(&[], &[VARY]).unwrap();
    let a = drawn.load_run(&drawn.plan.run(0).unwrap()).unwrap();
    let b = drawn.load_run(&drawn.plan.run(1).unwrap()).unwrap();
    assert!(!std::sync::Arc::ptr_eq(&a, &b));
    assert_ne!(a.schedule.params[1].value, b.schedule.params[1].value);
}
