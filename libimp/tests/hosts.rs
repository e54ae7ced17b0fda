//! libimp from C and C++: examples/embed/minimal.c compiled with the system gcc, and
//! examples/embed/mujoco_panda.cpp, compiled with g++ against MuJoCo's C library from the PyPI
//! `mujoco` wheel in .venv, which runs tasks/panda_wipe.imp in-process on a MuJoCo Panda; its
//! wipe force is printed beside the simulator's (`imp run`).

use imp_core::backends::sim_backend::{SimBackend, sim_config};
use imp_core::pipeline::{LoadOptions, load};
use imp_core::runtime::run::{RunOptions, run};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap()
}

/// The newest modification time of the Rust sources under `dir`.
fn newest_source(dir: &Path) -> std::time::SystemTime {
    let mut newest = std::time::SystemTime::UNIX_EPOCH;
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        let t = if path.is_dir() {
            newest_source(&path)
        } else if path.extension().is_some_and(|e| e == "rs") {
            entry.metadata().unwrap().modified().unwrap()
        } else {
            continue;
        };
        newest = newest.max(t);
    }
    newest
}

/// Where cargo put libimp.so: this test's folder's parent (`target/<profile>`). `cargo test`
/// does not build a cdylib, so a build command must have made it from the current sources.
fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(Path::parent).unwrap().to_path_buf();
    let so = dir.join("libimp.so");
    let built = std::fs::metadata(&so).and_then(|m| m.modified()).ok();
    let sources = newest_source(&root().join("src")).max(newest_source(&root().join("libimp/src")));
    assert!(
        built.is_some_and(|b| b >= sources),
        "{} is missing or older than the sources: run \
         `cargo build --profile test -p libimp --all-targets` first (scripts/test.sh does)",
        so.display()
    );
    dir
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("libimp-hosts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn python() -> PathBuf {
    root().join(".venv/bin/python")
}

/// The PyPI `mujoco` package's folder (its include/ and libmujoco.so.*).
fn mujoco_dir() -> PathBuf {
    let out = Command::new(python())
        .args([
            "-c",
            "import mujoco, os; print(os.path.dirname(mujoco.__file__))",
        ])
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "the MuJoCo host needs `mujoco` in .venv: run `bash scripts/setup.sh` ({})",
        String::from_utf8_lossy(&out.stderr)
    );
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

fn check(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{cmd:?} failed:\n{text}");
    text
}

/// `compiler` on examples/embed/`source` into `exe`, against include/imp.h and libimp.so, with
/// `lib_dirs` also searched for libraries at link and at run time.
fn compile(compiler: &str, source: &str, exe: &Path, lib_dirs: &[&Path]) -> Command {
    let mut cmd = Command::new(compiler);
    cmd.arg(root().join("examples/embed").join(source))
        .arg("-I")
        .arg(root().join("include"))
        .arg("-o")
        .arg(exe)
        .arg("-limp");
    for dir in std::iter::once(lib_dir().as_path()).chain(lib_dirs.iter().copied()) {
        cmd.arg("-L")
            .arg(dir)
            .arg(format!("-Wl,-rpath,{}", dir.display()));
    }
    cmd
}

fn panda_urdf() -> PathBuf {
    LoadOptions::default()
        .packages
        .resolve(
            "package://example-robot-data/robots/panda_description/urdf/panda.urdf",
            None,
        )
        .expect("the Panda URDF: run `bash scripts/setup.sh` and `source scripts/env.sh`")
}

#[test]
fn issue_25_minimal_c_host_compiles_with_gcc_and_runs_the_wipe() {
    let source = std::fs::read_to_string(root().join("examples/embed/minimal.c")).unwrap();
    let code = &source[source.find("#include").unwrap()..];
    let docs = std::fs::read_to_string(root().join("docs/embedding.md")).unwrap();
    assert!(
        docs.contains(&format!("```c\n{code}```")),
        "docs/embedding.md's C example is not examples/embed/minimal.c"
    );
    let exe = out_dir("c").join("minimal");
    check(compile("gcc", "minimal.c", &exe, &[]).args([
        "-std=c11",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
    ]));
    let text = check(Command::new(&exe).arg(root().join("tasks/panda_wipe.imp")));
    println!("{text}");
    assert!(text.contains("status 1 after"), "{text}");
    let last = std::fs::read_to_string(root().join("tasks/panda_wipe.imp")).unwrap();
    let last = last
        .lines()
        .rev()
        .find_map(|l| l.trim().strip_prefix("phase "))
        .unwrap();
    let last = last.split_whitespace().next().unwrap();
    assert!(text.contains(&format!("last phase {last}")), "{text}");
}

#[test]
fn issue_25_mujoco_panda_host_runs_the_wipe_in_process() {
    let dir = out_dir("mujoco");
    let mujoco = mujoco_dir();
    let libmujoco = std::fs::read_dir(&mujoco)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .find(|n| n.starts_with("libmujoco.so."))
        .expect("libmujoco.so.* in the mujoco wheel");
    let model = dir.join("panda.xml");
    check(
        Command::new(python())
            .arg(root().join("examples/embed/panda_mjcf.py"))
            .arg(panda_urdf())
            .arg(&model),
    );
    let exe = dir.join("mujoco_panda");
    check(
        compile("g++", "mujoco_panda.cpp", &exe, &[&mujoco])
            .args(["-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror"])
            .arg("-I")
            .arg(mujoco.join("include"))
            .arg(format!("-l:{libmujoco}")),
    );
    let text = check(
        Command::new(&exe)
            .arg(&model)
            .arg(root().join("tasks/panda_wipe.imp"))
            .arg(&dir),
    );
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap()
    };
    let (host, summary) = (read("host.json"), read("summary.json"));
    println!("{text}{host}");
    assert_eq!(host["status"], "succeeded", "{host}");
    assert_eq!(summary["outcome"]["status"], "succeeded");
    assert_eq!(
        summary["safety"]["safe_stop"], false,
        "{}",
        summary["safety"]
    );
    let phases = summary["phases"].as_array().unwrap();
    let press = phases.iter().find(|p| p["name"] == "press").expect("press");
    assert_eq!(
        press["ended_by"], "condition",
        "the press ended by its timeout: {press}"
    );
    let clearance = host["min_clearance_m"].as_f64().unwrap();
    assert!(
        clearance > -0.003,
        "the tool went {:.1} mm into the table",
        -1e3 * clearance
    );
    // The trace drained from the ring is the whole run, every 10th tick.
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let ticks = host["ticks"].as_u64().unwrap() as usize;
    assert_eq!(
        trace.lines().count(),
        1 + ticks.div_ceil(10),
        "{}",
        host["trace_dropped"]
    );

    // The same script in imp's own simulator.
    let path = root().join("tasks/panda_wipe.imp");
    let loaded = load(&path, &LoadOptions::default()).expect("panda_wipe loads");
    let mut sim = SimBackend::from_model(
        &loaded.model,
        &loaded.urdf_path,
        sim_config(&loaded.schedule, 0, false),
    )
    .expect("simulator");
    let s = run(
        &loaded.schedule,
        &loaded.model,
        &mut sim,
        &RunOptions::default(),
    )
    .unwrap();
    let sim_force = s.probes["press"].per_phase["wipe"].mean;
    let host_force = summary["probes"]["press"]["per_phase"]["wipe"]["mean"]
        .as_f64()
        .unwrap();
    // What the table felt: the host's unfiltered contact force, averaged over the wipe.
    let held = host["wipe_force_mean_n"].as_f64().unwrap();
    println!(
        "wipe force (mean over the wipe): MuJoCo contact {held:.2} N (imp's filtered reading \
         {host_force:.2} N), imp run (Rapier) {sim_force:.2} N; tool at most {:.2} mm into the \
         table; {:.1} us per tick (libimp debug build)",
        -1e3 * clearance.min(0.0),
        host["tick_us_mean"].as_f64().unwrap()
    );
    // The script's `wipe_force` is 10 N.
    assert!(
        (held - 10.0).abs() < 1.0,
        "the MuJoCo wipe held {held:.2} N, not 10 N"
    );
    assert!(
        (sim_force - 10.0).abs() < 1.0,
        "imp run's wipe held {sim_force:.2} N, not 10 N"
    );
}
