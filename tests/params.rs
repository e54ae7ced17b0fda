//! Script parameters: `param NAME = DEFAULT [in [LOW, HIGH]]` and `--set NAME=VALUE`, through
//! the library (`LoadOptions::params`) and the `imp` binary. Each bad `--set` gets its code, a
//! help line and a label at the param's declaration; the values show in `imp check --format
//! json`, `imp compile --emit json` and `summary.json`; and a `--set` changes what a run does.

#[path = "support/robots.rs"]
mod robots;

use imp::diagnostics::Diagnostic;
use imp::pipeline::{LoadOptions, Loaded, load_source};
use serde_json::Value;
use std::path::Path;

/// A Panda pressing its hand down on a table whose top is `table_z` with a spring of
/// `k_press`: the reference goes to 1 cm above the default table (the fingertips reach 1 cm
/// below the TCP), so on the default table the hand presses with about k × 2 cm.
const PRESS: &str = r#"robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}
param table_z = 0.10 m in [0 m, 0.3 m]
param k_press = 800 N/m in [100, 3000] N/m
param goal = [0.45, 0, 0.09] m
let down = quat_xyzw(1, 0, 0, 0)
scene {
    table top { at [0.45 m, 0 m, table_z - 2.5 cm]  size [0.5, 0.8, 0.05] m }
}
element hold = cartesian(hand) {
    stiffness diag(1500 N/m, 1500 N/m, k_press, 60 Nm/rad, 60 Nm/rad, 60 Nm/rad)
    damping diag(70 Ns/m, 70 Ns/m, 50 Ns/m, 3 Nms/rad, 3 Nms/rad, 3 Nms/rad)
    reference start
}
element posture = nullspace(hand) {
    stiffness 2 Nm/rad
    damping 1 Nms/rad
    reference start
}
probe height = tip_position(hand).z
probe press = tip_force(hand).z
task press {
    phase down for 2.5 s {
        add hold, posture
        move hold.reference to pose(goal, down) over 2 s min_jerk
    }
    phase rest for 1 s {
        move hold.reference by [0, 0, 0] over 0.5 s
    }
}
"#;

fn options(sets: &[(&str, &str)]) -> LoadOptions {
    LoadOptions {
        packages: robots::package_path(),
        params: sets
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
        ..LoadOptions::default()
    }
}

fn load_with(text: &str, sets: &[(&str, &str)]) -> Result<Loaded, Vec<Diagnostic>> {
    load_source("press.imp", text.to_string(), None, &options(sets))
}

/// The errors of loading `PRESS` with `sets`.
fn errors(sets: &[(&str, &str)]) -> Vec<Diagnostic> {
    match load_with(PRESS, sets) {
        Ok(_) => panic!("{sets:?} loaded"),
        Err(d) => d.into_iter().filter(Diagnostic::is_error).collect(),
    }
}

/// The one error of `sets`, which must have `code`, a help line and (`decl`) a label on the
/// declaration of that name.
fn one_error(sets: &[(&str, &str)], code: &str, decl: Option<&str>) -> Diagnostic {
    let errs = errors(sets);
    assert_eq!(errs.len(), 1, "{sets:?}: {errs:#?}");
    let d = errs.into_iter().next().unwrap();
    assert_eq!(d.code, code, "{sets:?}: {d:#?}");
    assert!(d.help.as_ref().is_some_and(|h| !h.is_empty()), "{d:#?}");
    if let Some(name) = decl {
        let span = d.primary_span().expect("a label at the declaration");
        let text = &PRESS[span.start as usize..span.end as usize];
        assert_eq!(text, name, "{d:#?}");
        let line = PRESS[..span.start as usize].lines().last().unwrap_or("");
        assert!(
            line.starts_with("param ") || line.starts_with("let "),
            "{d:#?}"
        );
    }
    d
}

fn param<'a>(params: &'a Value, name: &str) -> &'a Value {
    params
        .as_array()
        .and_then(|a| a.iter().find(|p| p["name"] == name))
        .unwrap_or_else(|| panic!("no param {name} in {params}"))
}

#[test]
fn set_values_in_the_scripts_units_replace_the_defaults() {
    let l = load_with(PRESS, &[]).expect("default");
    let p = &l.schedule.params;
    assert_eq!(p.len(), 3);
    assert_eq!((p[0].value.clone(), p[0].set), (vec![0.10], false));
    assert_eq!(p[0].bounds, Some([0.0, 0.3]));
    assert_eq!(p[2].value, vec![0.45, 0.0, 0.09]);
    for (text, want) in [
        ("12cm", 0.12),
        ("120 mm", 0.12),
        ("0.12 m", 0.12),
        (" 10 cm + 2 cm ", 0.12),
    ] {
        let l = load_with(PRESS, &[("table_z", text)]).expect(text);
        let z = &l.schedule.params[0];
        assert!(z.set, "{text}");
        assert!((z.value[0] - want).abs() < 1e-12, "{text}: {:?}", z.value);
        assert_eq!(z.default, vec![0.10]);
        // The scene's table moved with it: its centre is 2.5 cm below its top.
        let json = l.schedule.to_json(&l.model);
        let at = &json["objects"][0]["object"]["position_m"][2];
        assert!(
            (at.as_f64().unwrap() - (want - 0.025)).abs() < 1e-9,
            "{json}"
        );
    }
    // A gain, a vector (a plain 0 is zero in any unit), and a later `--set` of a name wins.
    let l = load_with(
        PRESS,
        &[
            ("k_press", "1200N/m"),
            ("goal", "[0.5 m, 0, 9cm]"),
            ("k_press", "1.5e3 N/m"),
        ],
    )
    .expect("set");
    assert_eq!(l.schedule.params[1].value, vec![1500.0]);
    assert_eq!(l.schedule.params[2].value, vec![0.5, 0.0, 0.09]);
    let json = l.schedule.to_json(&l.model);
    assert_eq!(json["elements"][0]["stiffness"][2][2], 1500.0, "{json}");
}

#[test]
fn an_unknown_name_is_reported_with_the_closest_param() {
    let d = one_error(&[("table_h", "12cm")], "imp::unknown-param", None);
    assert!(d.message.contains("`table_h`"), "{d:#?}");
    assert_eq!(d.help.as_deref(), Some("did you mean `table_z`?"));
    assert!(d.labels.is_empty(), "not in the script: {d:#?}");
    // Far from every param: the help lists them.
    let d = one_error(&[("xyz", "1")], "imp::unknown-param", None);
    assert!(
        d.help
            .as_ref()
            .unwrap()
            .contains("`table_z`, `k_press`, `goal`"),
        "{d:#?}"
    );
}

#[test]
fn a_set_of_a_let_says_it_is_a_let() {
    let d = one_error(
        &[("down", "quat_xyzw(0, 1, 0, 0)")],
        "imp::set-let",
        Some("down"),
    );
    assert!(d.message.contains("is a `let`"), "{d:#?}");
    assert!(d.help.as_ref().unwrap().contains("param down ="), "{d:#?}");
}

#[test]
fn a_malformed_value_is_reported_at_the_param() {
    for text in ["12+", "", "1.2 kN/m", "[1, 2", "fast", "\"12 cm\""] {
        let d = one_error(&[("k_press", text)], "imp::bad-set-value", Some("k_press"));
        assert!(d.message.contains("--set k_press="), "{text}: {d:#?}");
        assert!(d.help.as_ref().unwrap().contains("800N/m"), "{d:#?}");
    }
}

#[test]
fn a_wrong_unit_or_length_is_a_mismatch() {
    for (name, text, says) in [
        ("table_z", "5 N", "a number in N"),
        ("k_press", "800 Ns/m", "a number in Ns/m"),
        ("table_z", "[1, 2] cm", "a vector of 2 entries"),
        ("goal", "5 cm", "a number in m"),
        ("goal", "[0.4, 0.1] m", "a vector of 2 entries"),
        ("goal", "[0.4, 0.1, 0.1, 0] m", "a vector of 4 entries"),
    ] {
        let d = one_error(&[(name, text)], "imp::param-mismatch", Some(name));
        assert!(d.message.contains(says), "{name}={text}: {d:#?}");
    }
}

#[test]
fn a_value_outside_the_bounds_is_refused() {
    let d = one_error(
        &[("table_z", "31 cm")],
        "imp::param-out-of-bounds",
        Some("table_z"),
    );
    assert!(d.message.contains("[0, 0.3] m"), "{d:#?}");
    one_error(
        &[("k_press", "50 N/m")],
        "imp::param-out-of-bounds",
        Some("k_press"),
    );
    // The bounds themselves are inside.
    assert!(load_with(PRESS, &[("table_z", "0 m"), ("k_press", "3000 N/m")]).is_ok());
}

#[test]
fn bad_bounds_and_defaults_are_errors_in_the_script() {
    let check = |line: &str| -> Vec<Diagnostic> {
        let text = PRESS.replace("param goal = [0.45, 0, 0.09] m", line);
        match load_with(&text, &[]) {
            Ok(_) => panic!("{line} loaded"),
            Err(d) => d.into_iter().filter(Diagnostic::is_error).collect(),
        }
    };
    for (line, code, says) in [
        (
            "param goal = [0.45, 0, 0.09] m in [0, 1]",
            "imp::bad-param",
            "without a unit",
        ),
        (
            "param goal = [0.45, 0, 0.09] m in [1, 0] m",
            "imp::bad-param",
            "above its upper bound",
        ),
        (
            "param goal = [0.45, 0, 0.09] m in [0, 0.2] m",
            "imp::param-out-of-bounds",
            "the default of `goal`",
        ),
        ("param goal = gaol", "imp::unknown-name", "`gaol`"),
        (
            "param goal = pose([0.45, 0, 0.09] m, quat_xyzw(1, 0, 0, 0))",
            "imp::bad-param",
            "a pose",
        ),
    ] {
        let errs = check(line);
        assert!(
            errs.iter().any(|d| d.code == code
                && d.message.contains(says)
                && d.primary_span().is_some()
                && d.help.is_some()),
            "{line}: {errs:#?}"
        );
    }
}

#[test]
fn a_set_of_a_param_that_does_not_parse_adds_no_error() {
    let text = PRESS.replace("param k_press = 800 N/m", "param k_press = 800 N/m +");
    let errs = match load_with(&text, &[("k_press", "900 N/m")]) {
        Ok(_) => panic!("loaded"),
        Err(d) => d,
    };
    assert_eq!(errs[0].code, "imp::syntax-error", "{errs:#?}");
    assert!(
        errs.iter().all(|d| d.code != "imp::unknown-param"),
        "{errs:#?}"
    );
}

#[test]
fn param_stays_a_name_where_it_opens_no_item() {
    let text = PRESS.replace(
        "let down = quat_xyzw(1, 0, 0, 0)",
        "let down = quat_xyzw(1, 0, 0, 0)\nlet param = 2\nprobe in_param = tip_position(hand).x",
    );
    load_with(&text, &[]).expect("`param` as a name");
}

#[test]
fn fmt_lays_out_param_lines_and_keeps_their_meaning() {
    let messy = PRESS.replace(
        "param k_press = 800 N/m in [100, 3000] N/m",
        "param   k_press=800 N/m   in [ 100,3000 ]N/m",
    );
    let formatted = imp::fmt::format_source(&messy).expect("formats");
    assert!(
        formatted.contains("param k_press = 800 N/m in [100, 3000] N/m"),
        "{formatted}"
    );
    assert_eq!(
        imp::fmt::format_source(&formatted).expect("again"),
        formatted
    );
    let a = load_with(&formatted, &[("k_press", "900 N/m")]).expect("formatted");
    assert_eq!(a.schedule.params[1].value, vec![900.0]);
    assert_eq!(a.schedule.params[1].bounds, Some([100.0, 3000.0]));
}

use robots::run_imp as imp;

fn script_file(dir: &Path) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("press.imp");
    std::fs::write(&p, PRESS).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn the_cli_takes_set_and_shows_the_params_in_json() {
    let dir = std::env::temp_dir().join(format!("imp-params-cli-{}", std::process::id()));
    let f = script_file(&dir);
    let (code, out, err) = imp(&["check", &f, "--format", "json", "--set", "table_z=12cm"]);
    assert_eq!(code, 0, "{err}");
    let j: Value = serde_json::from_str(&out).expect("json");
    let z = param(&j["params"], "table_z");
    assert_eq!(z["default"], 0.1);
    assert_eq!(z["value"], 0.12);
    assert_eq!(z["set"], true);
    assert_eq!(z["unit"], "m");
    assert_eq!(z["bounds"], serde_json::json!([0.0, 0.3]));
    assert_eq!(z["line"], 6);
    assert_eq!(
        param(&j["params"], "goal")["value"],
        serde_json::json!([0.45, 0.0, 0.09])
    );
    assert_eq!(param(&j["params"], "k_press")["set"], false);

    let (code, out, err) = imp(&["compile", &f, "--set", "k_press=1200N/m"]);
    assert_eq!(code, 0, "{err}");
    let j: Value = serde_json::from_str(&out).expect("json");
    let k = param(&j["params"], "k_press");
    assert_eq!(
        (k["value"].clone(), k["set"].clone()),
        (1200.0.into(), true.into())
    );
    assert_eq!(j["elements"][0]["stiffness"][2][2], 1200.0);

    // Errors: exit 1 and the code, in the terminal and in the JSON (a did-you-mean, no span).
    let (code, _, err) = imp(&["check", &f, "--set", "k_pres=1200N/m"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("imp::unknown-param") && err.contains("k_press"),
        "{err}"
    );
    let (code, out, _) = imp(&["check", &f, "--format", "json", "--set", "down=1"]);
    assert_eq!(code, 1);
    let j: Value = serde_json::from_str(&out).expect("json");
    assert_eq!(j["diagnostics"][0]["code"], "imp::set-let", "{j}");
    assert_eq!(j["diagnostics"][0]["line"], 9, "{j}");
    let (code, _, err) = imp(&["compile", &f, "--set", "table_z=1 N"]);
    assert_eq!(code, 1);
    assert!(err.contains("imp::param-mismatch"), "{err}");
    let (code, _, err) = imp(&["run", &f, "--quiet", "--set", "table_z=1 m"]);
    assert_eq!(code, 1);
    assert!(err.contains("imp::param-out-of-bounds"), "{err}");
    // A `--set` without `=` is a usage error.
    let (code, _, err) = imp(&["check", &f, "--set", "table_z"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("NAME=VALUE"), "{err}");
    // A script without params: its JSON is as before, and a `--set` names no param.
    let lets = PRESS
        .replace(
            "param table_z = 0.10 m in [0 m, 0.3 m]",
            "let table_z = 0.10 m",
        )
        .replace(
            "param k_press = 800 N/m in [100, 3000] N/m",
            "let k_press = 800 N/m",
        )
        .replace("param goal", "let goal");
    let plain = dir.join("plain.imp");
    std::fs::write(&plain, lets).unwrap();
    let plain = plain.to_str().unwrap();
    let (code, out, err) = imp(&["check", plain, "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("\"params\""), "{out}");
    let (code, out, err) = imp(&["compile", plain]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("\"params\""), "{out}");
    let (code, _, err) = imp(&["check", plain, "--set", "x=1"]);
    assert_eq!(code, 1);
    assert!(err.contains("declares no param"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the script with `sets` and returns summary.json and what `imp run` printed.
fn run_press(dir: &Path, sets: &[&str]) -> (Value, String) {
    let f = script_file(dir);
    let report = dir.join("report");
    let mut args = vec!["run", f.as_str(), "--quiet", "--report"];
    let report_s = report.to_str().unwrap().to_string();
    args.push(&report_s);
    for s in sets {
        args.extend(["--set", s]);
    }
    let (code, _, err) = imp(&args);
    assert_eq!(code, 0, "{err}");
    let summary =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .expect("summary.json");
    (summary, err)
}

fn rest(s: &Value, probe: &str) -> f64 {
    s["probes"][probe]["per_phase"]["rest"]["mean"]
        .as_f64()
        .unwrap_or_else(|| panic!("no {probe} in rest: {s}"))
}

#[test]
fn a_set_changes_the_run() {
    let base = std::env::temp_dir().join(format!("imp-params-run-{}", std::process::id()));
    let (default, printed) = run_press(&base.join("default"), &[]);
    assert!(!printed.contains("param "), "{printed}");
    let (low, printed) = run_press(&base.join("low"), &["table_z=5cm"]);
    assert!(
        printed.contains("param table_z = 0.05 m (set; default 0.1 m)"),
        "{printed}"
    );
    let (stiff, _) = run_press(&base.join("stiff"), &["k_press=1600N/m"]);
    // On the default table the hand rests on its top (the TCP about 1 cm above it) and presses
    // with about 800 N/m × 2 cm; 5 cm lower, it reaches its reference in the air.
    let (h, f) = (rest(&default, "height"), rest(&default, "press"));
    assert!((0.105..0.115).contains(&h), "default: TCP at {h:.4} m");
    assert!((8.0..25.0).contains(&f), "default: {f:.1} N");
    let (h_low, f_low) = (rest(&low, "height"), rest(&low, "press"));
    assert!(
        (h_low - 0.09).abs() < 0.004,
        "table at 5 cm: TCP at {h_low:.4} m"
    );
    assert!(f_low.abs() < 1.0, "table at 5 cm: {f_low:.1} N");
    // Twice the spring presses about twice as hard on the same table.
    let f_stiff = rest(&stiff, "press");
    assert!(
        (1.5..2.5).contains(&(f_stiff / f)),
        "{f_stiff:.1} N with 1600 N/m against {f:.1} N with 800 N/m"
    );
    // summary.json names the values used.
    let z = param(&low["params"], "table_z");
    assert_eq!(
        (z["value"].clone(), z["set"].clone()),
        (0.05.into(), true.into())
    );
    assert_eq!(param(&default["params"], "table_z")["set"], false);
    assert_eq!(param(&stiff["params"], "k_press")["value"], 1600.0);
    let _ = std::fs::remove_dir_all(&base);
}

/// The object called `name` in a compiled schedule's JSON.
fn object(json: &Value, name: &str) -> Value {
    json["objects"]
        .as_array()
        .and_then(|a| a.iter().find(|o| o["name"] == name))
        .map(|o| o["object"].clone())
        .unwrap_or_else(|| panic!("no object {name}"))
}

/// The tasks' params move what they say they move, and only that: the wipe's table (not its
/// approach) and the peg's hole.
#[test]
fn the_tasks_params_move_their_scene() {
    let load_task = |path: &str, sets: &[(&str, &str)]| {
        imp::pipeline::load(&robots::crate_dir().join(path), &options(sets))
            .unwrap_or_else(|d| panic!("{path} {sets:?}: {d:#?}"))
    };
    let wipe = load_task("tasks/panda_wipe.imp", &[]);
    let high = load_task("tasks/panda_wipe.imp", &[("table_z", "12cm")]);
    let (a, b) = (
        wipe.schedule.to_json(&wipe.model),
        high.schedule.to_json(&high.model),
    );
    let z = |j: &Value| object(j, "top")["position_m"][2].as_f64().unwrap();
    assert!((z(&a) - 0.075).abs() < 1e-12, "{}", z(&a));
    assert!((z(&b) - 0.095).abs() < 1e-12, "{}", z(&b));
    assert_eq!(
        a["phases"], b["phases"],
        "the approach does not know the table"
    );
    let peg = load_task("tasks/panda_peg.imp", &[("hole_offset", "[-5, 7] mm")]);
    let j = peg.schedule.to_json(&peg.model);
    assert_eq!(
        object(&j, "fixture")["hole_m"],
        serde_json::json!([-0.005, 0.007])
    );
}
