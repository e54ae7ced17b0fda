//! Property tests of the issue-14 syntax: random include cycles, `repeat ... max 0` (and other
//! bad counts), `goto` to unknown phases and `run` with an argument in the wrong unit each give
//! a diagnostic with its code and a span on the offending text, and never a panic.

use imp::check::{CheckOptions, CheckResult, check_with};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::Path;

const CASES: usize = 60;

const HEAD: &str = "robot r = urdf(\"none.urdf\") {\n    arm left = chain(base -> tip)\n}\nelement hold = cartesian(left) { stiffness 300 N/m  damping 20 Ns/m }\n";

fn check_in(dir: Option<&Path>, name: &str, text: &str) -> CheckResult {
    let opts = CheckOptions {
        file_name: name.to_string(),
        base_dir: dir.map(Path::to_path_buf),
        ..CheckOptions::default()
    };
    match std::panic::catch_unwind(|| check_with(text, &opts)) {
        Ok(r) => r,
        Err(_) => panic!("check panicked on:\n{text}"),
    }
}

/// The diagnostic with `code` whose primary span covers exactly `want` in its file.
fn assert_at(r: &CheckResult, code: &str, file: &str, want: &str, text: &str) {
    let found = r.diagnostics.iter().any(|d| {
        d.code == code
            && d.source.as_ref().is_some_and(|s| {
                s.name == file
                    && d.primary_span()
                        .is_some_and(|sp| s.text.get(sp.range()) == Some(want))
            })
    });
    let all: Vec<String> = r
        .diagnostics
        .iter()
        .map(|d| format!("{} {} {:?}", d.code, d.message, d.primary_span()))
        .collect();
    assert!(
        found,
        "no {code} at `{want}` in {file}: {all:#?}\n-----\n{text}"
    );
}

fn name(rng: &mut StdRng) -> String {
    let n = rng.random_range(1..8);
    // Letters then `_x`: never a keyword.
    (0..n)
        .map(|_| (b'a' + rng.random_range(0..26u8)) as char)
        .collect::<String>()
        + "_x"
}

#[test]
fn issue_14_include_cycles_are_reported_at_the_closing_include() {
    let mut rng = StdRng::seed_from_u64(0x14_0001);
    let root = std::env::temp_dir().join(format!("imp-props-{}", std::process::id()));
    for case in 0..CASES / 3 {
        let dir = root.join(format!("c{case}"));
        std::fs::create_dir_all(dir.join("lib")).expect("dir");
        // main.imp -> lib/f1.imp -> ... -> lib/fn.imp -> lib/f1.imp (or main.imp itself).
        let n = rng.random_range(1..5);
        let back_to_main = rng.random_bool(0.3);
        for k in 1..=n {
            let next = if k < n {
                format!("f{}.imp", k + 1)
            } else if back_to_main {
                "../main.imp".to_string()
            } else {
                "f1.imp".to_string()
            };
            let body = format!("include \"{next}\"\nlet c{k} = {k} m\n");
            std::fs::write(dir.join(format!("lib/f{k}.imp")), body).expect("write");
        }
        let main =
            format!("include \"lib/f1.imp\"\n{HEAD}task t {{ phase a for 1 s {{ add hold }} }}\n");
        std::fs::write(dir.join("main.imp"), &main).expect("write");
        let main_name = dir.join("main.imp").display().to_string();
        let r = check_in(Some(&dir), &main_name, &main);
        let last = dir.join(format!("lib/f{n}.imp")).display().to_string();
        let closing = if back_to_main {
            "\"../main.imp\""
        } else {
            "\"f1.imp\""
        };
        let shown = std::fs::read_to_string(dir.join(format!("lib/f{n}.imp"))).expect("read");
        assert_at(&r, "imp::bad-include", &last, closing, &shown);
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn issue_14_bad_repeat_counts_are_reported_at_the_count() {
    let mut rng = StdRng::seed_from_u64(0x14_0002);
    let bad = ["0", "-1", "0.5", "2.5", "1001", "3 s", "2 m", "\"x\""];
    for _ in 0..CASES {
        let count = bad[rng.random_range(0..bad.len())];
        let until = rng.random_bool(0.5);
        let head = if until {
            format!("repeat until elapsed > 5 s max {count}")
        } else {
            format!("repeat {count}")
        };
        let ph = name(&mut rng);
        let text = format!(
            "{HEAD}task t {{\n    phase a for 1 s {{ add hold }}\n    {head} {{ phase {ph} for 1 s {{ }} }}\n}}\n"
        );
        let r = check_in(None, "p.imp", &text);
        assert_at(&r, "imp::invalid-value", "p.imp", count, &text);
    }
}

#[test]
fn issue_14_goto_unknown_phase_is_reported_at_the_name() {
    let mut rng = StdRng::seed_from_u64(0x14_0003);
    for _ in 0..CASES {
        let target = name(&mut rng);
        let how = match rng.random_range(0..3) {
            0 => format!("when elapsed > 1 s goto {target}"),
            1 => format!("on done goto {target}"),
            _ => String::new(),
        };
        let then = if how.is_empty() {
            format!(" then goto {target}")
        } else {
            String::new()
        };
        let text = format!(
            "{HEAD}task t {{\n    phase a for 1 s {{ add hold {how} }}{then}\n    phase b for 1 s {{ }}\n}}\n"
        );
        let r = check_in(None, "g.imp", &text);
        assert_at(&r, "imp::unknown-name", "g.imp", &target, &text);
    }
}

#[test]
fn issue_14_sequence_argument_in_the_wrong_unit_is_reported_at_the_argument() {
    let mut rng = StdRng::seed_from_u64(0x14_0004);
    let units = [
        ("cm", "m"),
        ("s", "s"),
        ("N", "N"),
        ("deg", "rad"),
        ("Hz", "Hz"),
    ];
    for _ in 0..CASES {
        let (pu, _) = units[rng.random_range(0..units.len())];
        // An argument in another unit (or none).
        let (au, _) = loop {
            let u = units[rng.random_range(0..units.len())];
            if u.1 != units.iter().find(|x| x.0 == pu).map_or("", |x| x.1) {
                break u;
            }
        };
        let value = format!("{} {au}", rng.random_range(1..50));
        let p = name(&mut rng);
        let n_params = rng.random_range(1..4);
        let k = rng.random_range(0..n_params);
        let params: Vec<String> = (0..n_params)
            .map(|i| {
                if i == k {
                    format!("{p}: {pu}")
                } else {
                    format!("q{i}: s")
                }
            })
            .collect();
        let args: Vec<String> = (0..n_params)
            .map(|i| {
                if i == k {
                    value.clone()
                } else {
                    "1 s".to_string()
                }
            })
            .collect();
        let text = format!(
            "{HEAD}sequence seq({}) {{ phase s1 for 1 s {{ }} }}\ntask t {{\n    phase a for 1 s {{ add hold }}\n    run seq({})\n}}\n",
            params.join(", "),
            args.join(", ")
        );
        let r = check_in(None, "s.imp", &text);
        assert_at(&r, "imp::unit-mismatch", "s.imp", &value, &text);
    }
}
