//! `imp fmt` (issue 15): the repository's scripts are in the canonical layout; idempotent on
//! every script in `tasks/` and `tests/ui/ok` and on 500 mutated scripts that parse, meaning kept
//! (`imp compile --emit json` before and after), every comment kept in order, and a script with
//! syntax errors left untouched by the command.

#[path = "support/mutate.rs"]
mod mutate_support;
#[path = "support/robots.rs"]
mod robots;

use imp::fmt::format_source;
use imp::pipeline::{LoadOptions, load_source};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn scripts(dir: &str) -> Vec<(PathBuf, String)> {
    let mut v: Vec<(PathBuf, String)> = std::fs::read_dir(Path::new(ROOT).join(dir))
        .expect("folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "imp"))
        .map(|p| {
            let t = std::fs::read_to_string(&p).expect("read");
            (p, t)
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no scripts in {dir}");
    v
}

/// The comments of a script, found independently of the formatter: the text from the first
/// `#` outside a string to the end of each line.
fn comments(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let mut in_str = false;
        for (i, c) in line.char_indices() {
            match c {
                '"' => in_str = !in_str,
                '#' if !in_str => {
                    out.push(line[i..].trim_end().to_string());
                    break;
                }
                _ => {}
            }
        }
    }
    out
}

fn assert_idempotent(name: &str, text: &str) -> bool {
    let once = match format_source(text) {
        Ok(o) => o,
        Err(d) if d.iter().all(|d| d.code == "imp::syntax-error") => return false,
        Err(d) => panic!("{name}: not formatted: {d:#?}\n-----\n{text}\n-----"),
    };
    let twice = format_source(&once).unwrap_or_else(|d| panic!("{name}: {d:#?}\n{once}"));
    assert_eq!(once, twice, "{name}: formatting twice changed it");
    assert_eq!(comments(text), comments(&once), "{name}: a comment changed");
    assert!(
        !once.contains("\n\n\n") && !once.lines().any(|l| l.ends_with(' ')),
        "{name}: blank-line runs or trailing spaces left:\n{once}"
    );
    true
}

#[test]
fn issue_15_fmt_is_idempotent_on_tasks_and_ui_ok() {
    for dir in ["tasks", "tests/ui/ok"] {
        for (p, text) in scripts(dir) {
            assert!(
                assert_idempotent(&p.display().to_string(), &text),
                "{} does not parse",
                p.display()
            );
        }
    }
}

#[test]
fn issue_15_fmt_is_idempotent_on_500_mutated_scripts_that_parse() {
    let all: Vec<(PathBuf, String)> = scripts("tasks")
        .into_iter()
        .chain(scripts("tests/ui/ok"))
        .collect();
    let mut rng = StdRng::seed_from_u64(0x15f0_2026);
    let (mut parsed, mut tried) = (0, 0);
    while parsed < 500 {
        tried += 1;
        assert!(tried < 50_000, "only {parsed} of {tried} mutations parsed");
        let (p, text) = &all[rng.random_range(0..all.len())];
        let m = mutate_support::mutate(text, &mut rng);
        let name = format!("{} (mutation {tried})", p.display());
        if assert_idempotent(&name, &m) {
            parsed += 1;
        }
    }
}

/// `text` laid out badly: every indentation replaced, every space between tokens (outside
/// strings and comments) widened, trailing spaces added. Spaces only: a tab may not stand
/// between a number and its unit.
fn scramble(text: &str, rng: &mut StdRng) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let body = line.trim_start();
        out.push_str(&" ".repeat(rng.random_range(0..7)));
        let mut in_str = false;
        let mut in_comment = false;
        for c in body.chars() {
            match c {
                '"' if !in_comment => in_str = !in_str,
                '#' if !in_str => in_comment = true,
                _ => {}
            }
            out.push(c);
            if c == ' ' && !in_str && !in_comment {
                out.push_str(&" ".repeat(rng.random_range(0..3)));
            }
            if c == ',' && !in_str && !in_comment && rng.random_bool(0.3) {
                out.push(' ');
            }
        }
        out.push_str(&" ".repeat(rng.random_range(0..2)));
        out.push('\n');
    }
    out
}

fn compile_json(name: &str, text: &str) -> String {
    let opts = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    let base = Path::new(ROOT).join("tasks");
    match load_source(name, text.to_string(), Some(base), &opts) {
        Ok(l) => serde_json::to_string_pretty(&l.schedule.to_json(&l.model)).expect("json"),
        Err(d) => panic!("{name} does not compile: {d:#?}\n{text}"),
    }
}

#[test]
fn issue_15_fmt_keeps_the_compiled_schedule_of_every_task() {
    let mut rng = StdRng::seed_from_u64(15);
    for (p, text) in scripts("tasks") {
        let name = p.display().to_string();
        let before = compile_json(&name, &text);
        let messy = scramble(&text, &mut rng);
        assert_ne!(messy, text);
        let formatted = format_source(&messy).unwrap_or_else(|d| panic!("{name}: {d:#?}"));
        assert_eq!(
            format_source(&text).ok().as_deref(),
            Some(formatted.as_str()),
            "{name}: the scrambled script formats differently from the original"
        );
        assert_eq!(
            before,
            compile_json(&name, &formatted),
            "{name}: meaning changed"
        );
    }
}

fn imp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imp"))
}

#[test]
fn issue_15_fmt_cli_check_rewrite_and_broken_file() {
    let dir = std::env::temp_dir().join(format!("imp-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let messy = dir.join("messy.imp");
    let broken = dir.join("broken.imp");
    std::fs::write(&messy, "let  a=5 N/m   # k\n\n\n\nlet b = [1,2, 3] m\n").expect("w");
    let broken_text = "let a = 5 N/\nlet   b = 2 m\n";
    std::fs::write(&broken, broken_text).expect("w");

    let out = imp()
        .arg("fmt")
        .arg("--check")
        .arg(&messy)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let diff = String::from_utf8_lossy(&out.stdout);
    assert!(
        diff.contains("-let  a=5 N/m   # k") && diff.contains("+let a = 5 N/m  # k"),
        "{diff}"
    );
    assert!(
        std::fs::read_to_string(&messy)
            .expect("r")
            .contains("let  a=5"),
        "--check wrote"
    );

    let out = imp().arg("fmt").arg(&dir).output().expect("run");
    // The broken file makes the run fail; the other one is formatted anyway.
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("imp::syntax-error"),
        "{out:?}"
    );
    assert_eq!(
        std::fs::read_to_string(&broken).expect("r"),
        broken_text,
        "broken file touched"
    );
    assert_eq!(
        std::fs::read_to_string(&messy).expect("r"),
        "let a = 5 N/m  # k\n\nlet b = [1, 2, 3] m\n"
    );
    let out = imp()
        .arg("fmt")
        .arg("--check")
        .arg(&messy)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(out.stdout.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The repository's scripts are in the canonical layout: `imp fmt --check tasks/ tests/ui/ok/`
/// exits 0 (it prints a diff and exits 1 otherwise; run `imp fmt` on the file it names).
#[test]
fn every_script_in_tasks_and_ui_ok_is_in_the_canonical_layout() {
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .current_dir(ROOT)
        .args(["fmt", "--check", "tasks/", "tests/ui/ok/"])
        .output()
        .expect("run imp fmt --check");
    assert!(
        out.status.success(),
        "imp fmt --check tasks/ tests/ui/ok/ exited {:?}:\n{}{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
