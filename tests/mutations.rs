//! Robustness of parse + check: thousands of deterministic random mutations of the `tasks/`
//! scripts and of the fixtures of the newer syntax (`repeat until`, `sequence`/`run`, `include`,
//! rotations; truncations, deleted and duplicated lines, swapped tokens, garbage bytes) must never
//! panic, and every diagnostic must point inside the file it names (the mutated script, or an
//! included file).

#[path = "support/mutate.rs"]
mod mutate_support;
#[path = "support/robots.rs"]
mod robots;
use mutate_support::mutate;

use imp::check::{CheckOptions, check_with};
use imp::model::resolve::PackagePath;
use rand::SeedableRng;
use rand::rngs::StdRng;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Mutations per script in CI; `IMP_MUTATIONS=N` and `IMP_MUTATION_SEED=S` run a longer or
/// different (still reproducible) sweep by hand.
const MUTATIONS_PER_SCRIPT: usize = 400;

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The fixtures with the syntax of issue 14 (mutated along with `tasks/`).
const NEW_SYNTAX: &[&str] = &[
    "tests/ui/ok/repeat.imp",
    "tests/ui/ok/repeat-until.imp",
    "tests/ui/ok/sequence.imp",
    "tests/ui/ok/include.imp",
    "tests/ui/ok/move-rotate.imp",
    "tests/ui/ok/reactions.imp",
];

fn scripts() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(Path::new(ROOT).join("tasks"))
        .expect("tasks/")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "imp"))
        .chain(NEW_SYNTAX.iter().map(|f| Path::new(ROOT).join(f)))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("read script");
            (p.display().to_string(), text)
        })
        .collect();
    v.sort();
    v
}

fn assert_spans_inside(name: &str, text: &str, packages: &PackagePath) {
    // Includes resolve from the script's folder, as for `imp check`.
    let opts = CheckOptions {
        file_name: name.to_string(),
        packages: packages.clone(),
        base_dir: Path::new(name).parent().map(Path::to_path_buf),
        ..CheckOptions::default()
    };
    let result = std::panic::catch_unwind(|| check_with(text, &opts));
    let r = match result {
        Ok(r) => r,
        Err(_) => panic!("check panicked on this input ({name}):\n-----\n{text}\n-----"),
    };
    for d in &r.diagnostics {
        if d.is_error() {
            assert!(
                !d.labels.is_empty(),
                "error without a span: {}\n{text}",
                d.message
            );
        }
        for note in std::iter::once(d).chain(d.related()) {
            // The file the labels point into: the script, or an included file.
            let file = note.source.as_ref().map_or(text, |s| s.text.as_str());
            for l in &note.labels {
                let (s, e) = (l.span.start as usize, l.span.end as usize);
                assert!(
                    s <= e
                        && e <= file.len()
                        && file.is_char_boundary(s)
                        && file.is_char_boundary(e),
                    "span {s}..{e} outside the file of {} bytes ({}): {}\n-----\n{text}\n-----",
                    file.len(),
                    note.code,
                    note.message
                );
            }
        }
        // Rendering must not fail either.
        let _ = d.render(100);
    }
}

#[test]
fn issue_2_random_mutations_never_panic_and_spans_stay_inside() {
    let packages = robots::package_path();
    let no_model = PackagePath::default();
    let mut rng = StdRng::seed_from_u64(env_or("IMP_MUTATION_SEED", 0x13a9_2026));
    let per_script = env_or("IMP_MUTATIONS", MUTATIONS_PER_SCRIPT as u64) as usize;
    let mut count = 0;
    for (name, text) in scripts() {
        for i in 0..per_script {
            let m = mutate(&text, &mut rng);
            // Loading the URDF costs time: use it for one mutation in ten.
            let packages = if i % 10 == 0 { &packages } else { &no_model };
            assert_spans_inside(&name, &m, packages);
            count += 1;
        }
    }
    assert!(count >= 6 * per_script, "only {count} mutations ran");
}

#[test]
fn issue_2_deep_nesting_is_an_error_not_a_crash() {
    for open in ["(", "[", "{"] {
        for depth in [10usize, 63, 64, 65, 500, 5000] {
            let close = match open {
                "(" => ")",
                "[" => "]",
                _ => "}",
            };
            let text = format!("let x = {}1{}\n", open.repeat(depth), close.repeat(depth));
            assert_spans_inside("deep.imp", &text, &PackagePath::default());
        }
    }
}

#[test]
fn issue_2_edge_inputs() {
    for text in [
        "",
        "\n",
        "#",
        "# allow(",
        "\"",
        "robot",
        "task t {",
        "let = ",
        "\u{feff}robot",
    ] {
        assert_spans_inside("edge.imp", text, &PackagePath::default());
    }
}

#[test]
fn issue_2_long_and_deep_expressions_do_not_overflow_the_stack() {
    let chain = |n: usize| vec!["1 m"; n].join(" + ");
    let negs = |n: usize| format!("{}1", "- ".repeat(n));
    let mut inputs = vec![
        format!("let x = {}\n", chain(10)),
        format!("let x = {}\n", chain(100_000)),
        format!("let x = {}\n", negs(100_000)),
        format!("let x = {}\n", "1 * ".repeat(50_000) + "1"),
    ];
    // As deep and as long as allowed at every level.
    let mut e = chain(30);
    for _ in 0..31 {
        e = format!("({e}) + {}", chain(30));
    }
    inputs.push(format!("let x = {e}\n"));
    for text in &inputs {
        assert_spans_inside("long.imp", text, &PackagePath::default());
    }
}
