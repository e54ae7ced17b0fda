//! `imp compile --emit json` is plain JSON: every script in `tasks/` compiles to values with
//! named fields, and no string in them looks like Rust `Debug` output.

#[path = "support/robots.rs"]
mod robots;

use imp::pipeline::{LoadOptions, load};
use serde_json::Value;

/// Whether `s` looks like Rust `Debug` output: `Name(`, `Name {`, `Some(`, `None`, nalgebra
/// storage names.
fn looks_like_debug(s: &str) -> bool {
    if [
        "VecStorage",
        "ArrayStorage",
        "nrows",
        "Dyn(",
        "Const",
        "Some(",
        "None",
    ]
    .iter()
    .any(|w| s.contains(w))
    {
        return true;
    }
    let b = s.as_bytes();
    b.iter().enumerate().any(|(i, &c)| {
        (c == b'(' || c == b'{') && {
            let head = s[..i].trim_end();
            let word: String = head
                .chars()
                .rev()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            word.chars().last().is_some_and(|c| c.is_ascii_uppercase())
        }
    })
}

fn debug_strings(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::String(s) if looks_like_debug(s) => out.push(format!("{path}: {s}")),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| debug_strings(x, &format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| debug_strings(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

#[test]
fn issue_14_detector_knows_debug_output() {
    assert!(looks_like_debug(
        "Joints(VecStorage { data: [0.1], nrows: Dyn(7), ncols: U1 })"
    ));
    assert!(looks_like_debug("Pose(PoseRef { base: Start })"));
    assert!(looks_like_debug("Some(WrenchLimit { force: None })"));
    assert!(looks_like_debug("Any([Spanned { node: Time(1.0) }])"));
    for ok in [
        "hold_l",
        "left_gripper",
        "min_jerk",
        "tasks/shoeshine.imp",
        "left_s0",
    ] {
        assert!(!looks_like_debug(ok), "{ok}");
    }
}

#[test]
fn issue_14_compile_json_of_every_task_is_plain() {
    let dir = robots::crate_dir().join("tasks");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("tasks/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "imp"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    let options = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    for f in files {
        let loaded = load(&f, &options).unwrap_or_else(|d| panic!("{}: {d:#?}", f.display()));
        let json = loaded.schedule.to_json(&loaded.model);
        let mut bad = Vec::new();
        debug_strings(&json, "$", &mut bad);
        assert!(bad.is_empty(), "{}:\n{}", f.display(), bad.join("\n"));
        // Every action and condition is an object with named fields.
        for p in json["phases"].as_array().expect("phases") {
            for a in p["actions"].as_array().expect("actions") {
                assert!(a["action"].is_object(), "{}: {a}", f.display());
            }
            if !p["until"].is_null() {
                assert!(p["until"]["condition"].is_object(), "{}: {p}", f.display());
            }
        }
        for e in json["elements"].as_array().expect("elements") {
            assert!(
                e["reference"].is_object() || e["reference"].is_null(),
                "{}: {e}",
                f.display()
            );
        }
    }
}

#[test]
fn issue_14_items_of_included_files_name_their_file_and_line() {
    let options = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    let path = robots::crate_dir().join("tasks/shoeshine.imp");
    let loaded = load(&path, &options).unwrap_or_else(|d| panic!("{d:#?}"));
    let json = loaded.schedule.to_json(&loaded.model);
    let lib = std::fs::read_to_string(robots::crate_dir().join("tasks/lib/shoeshine_setup.imp"))
        .expect("lib");
    let line_of = |text: &str, what: &str| {
        text.lines()
            .position(|l| l.trim_start().starts_with(what))
            .map(|i| i + 1)
            .expect(what)
    };
    let phase = |name: &str| {
        json["phases"]
            .as_array()
            .expect("phases")
            .iter()
            .find(|p| p["name"] == name)
            .cloned()
            .expect(name)
    };
    // `home` comes from the sequence in the included file; `buff` is the script's own.
    let home = phase("home");
    assert!(
        home["file"]
            .as_str()
            .is_some_and(|f| f.ends_with("tasks/lib/shoeshine_setup.imp")),
        "{home}"
    );
    assert_eq!(home["line"], line_of(&lib, "phase home"));
    let buff = phase("buff");
    assert!(buff.get("file").is_none(), "{buff}");
    let own = std::fs::read_to_string(&path).expect("script");
    assert_eq!(buff["line"], line_of(&own, "phase buff"));
    let hold = json["elements"]
        .as_array()
        .expect("elements")
        .iter()
        .find(|e| e["name"] == "hold_l")
        .cloned()
        .expect("hold_l");
    assert_eq!(hold["line"], line_of(&lib, "element hold_l"));
}
