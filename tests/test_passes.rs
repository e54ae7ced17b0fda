//! Which tests CI runs twice: `tests/baxter_dependent.txt` lists the test targets whose results
//! depend on which Baxter the lookup loads, and CI's second pass (`IMP_NO_SHARED=1 bash
//! scripts/test.sh --baxter-only`, hpp-baxter instead of the thesis's file) reruns exactly those.
//! These tests keep the list from going stale: a target that loads Baxter through the lookup and
//! is not listed fails here, as does a listed target that no longer loads it. Also the probe with
//! which `scripts/test.sh` decides whether to run the tests that need the thesis's exact file.

#[path = "support/robots.rs"]
mod robots;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const LIST: &str = "tests/baxter_dependent.txt";

/// What an `ignore` reason starts with on a test that needs the thesis's exact Baxter URDF.
const NEEDS_THESIS: &str = "#[ignore = \"needs the thesis's Baxter URDF";

/// Public items of `tests/support/robots.rs` whose name says Baxter or thesis but which look up
/// no model: they take the URDF as an argument or carry the thesis's joint data, or name
/// hpp-baxter, which loads the same file in both passes. Every other such item counts as the
/// Baxter lookup, so that a new one is covered before anyone lists it here.
const MODEL_FREE: &[&str] = &[
    "hpp_baxter_urdf",
    "baxter_hand",
    "BAXTER_ARMATURE",
    "baxter_armature",
    "baxter_sim_config",
    "baxter_nominal_angle",
];

/// Text that makes an `imp` process look Baxter up thesis-first: a script's URI, or
/// `imp sim-serve --robot baxter`.
const PRODUCT_LOOKUPS: &[&str] = &[
    "package://baxter_description",
    "\"--robot\", \"baxter\"",
    "--robot baxter",
];

/// A test target: `test` for `tests/NAME.rs`, `bench` for `benches/NAME.rs`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Target {
    kind: String,
    name: String,
}

impl Target {
    fn file(&self) -> PathBuf {
        let dir = if self.kind == "bench" {
            "benches"
        } else {
            "tests"
        };
        Path::new(ROOT).join(dir).join(format!("{}.rs", self.name))
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.kind, self.name)
    }
}

/// `tests/baxter_dependent.txt`: `baxter KIND NAME`, `exempt KIND NAME REASON`,
/// `thesis KIND NAME TEST`.
#[derive(Default)]
struct List {
    baxter: BTreeSet<Target>,
    exempt: BTreeMap<Target, String>,
    thesis: BTreeSet<(Target, String)>,
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn parse_list() -> List {
    let mut list = List::default();
    for (n, line) in read(&Path::new(ROOT).join(LIST)).lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = || format!("{LIST}:{}: `{line}`", n + 1);
        assert!(words.len() >= 3, "{}: expected `WHAT KIND NAME ...`", at());
        assert!(
            ["test", "bench"].contains(&words[1]),
            "{}: KIND is `test` or `bench`",
            at()
        );
        let target = Target {
            kind: words[1].to_string(),
            name: words[2].to_string(),
        };
        assert!(
            target.file().is_file(),
            "{}: no file {}",
            at(),
            target.file().display()
        );
        let rest = words[3..].join(" ");
        match words[0] {
            "baxter" if rest.is_empty() => assert!(list.baxter.insert(target), "{}: twice", at()),
            "exempt" if !rest.is_empty() => assert!(
                list.exempt.insert(target, rest).is_none(),
                "{}: twice",
                at()
            ),
            "thesis" if words.len() == 4 => assert!(list.thesis.insert((target, rest))),
            _ => panic!(
                "{}: expected `baxter KIND NAME`, `exempt KIND NAME REASON` or \
                 `thesis KIND NAME TEST`",
                at()
            ),
        }
    }
    list
}

/// Every test target: `tests/*.rs` and `benches/*.rs`.
fn targets() -> Vec<Target> {
    let mut all = Vec::new();
    for (kind, dir) in [("test", "tests"), ("bench", "benches")] {
        for entry in std::fs::read_dir(Path::new(ROOT).join(dir)).expect(dir) {
            let path = entry.expect("directory entry").path();
            if path.extension().is_some_and(|e| e == "rs") {
                let name = path.file_stem().expect("a name").to_string_lossy();
                all.push(Target {
                    kind: kind.to_string(),
                    name: name.into_owned(),
                });
            }
        }
    }
    all.sort();
    all
}

/// Whether `text` uses the item `name` (not as part of a longer identifier): a function (a
/// lower-case name) where it is called, `name(`, so that a function named like a word
/// (`shoeshine`) is not found in prose; a constant anywhere.
fn has_ident(text: &str, name: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let function = name.chars().any(|c| c.is_lowercase());
    text.match_indices(name).any(|(i, _)| {
        let next = text[i + name.len()..].chars().next();
        !text[..i].chars().next_back().is_some_and(ident)
            && if function {
                next == Some('(')
            } else {
                !next.is_some_and(ident)
            }
    })
}

/// The support modules `file` declares (`mod NAME;`, with `#[path = "..."]` or as
/// `NAME/mod.rs`), and theirs.
fn modules(file: &Path, out: &mut BTreeSet<PathBuf>) {
    let dir = file.parent().expect("a folder");
    let text = read(file);
    let mut path_attr: Option<String> = None;
    for line in text.lines().map(str::trim) {
        if let Some(p) = line
            .strip_prefix("#[path = \"")
            .and_then(|l| l.strip_suffix("\"]"))
        {
            path_attr = Some(p.to_string());
            continue;
        }
        let decl = line.strip_prefix("pub ").unwrap_or(line);
        if let Some(name) = decl.strip_prefix("mod ").and_then(|l| l.strip_suffix(';')) {
            let module = match path_attr.take() {
                Some(p) => dir.join(p),
                None => dir.join(name).join("mod.rs"),
            };
            // One name per file: `benches/../tests/x/mod.rs` is `tests/x/mod.rs`.
            let module = module
                .canonicalize()
                .unwrap_or_else(|e| panic!("{}: {e}", module.display()));
            if out.insert(module.clone()) {
                modules(&module, out);
            }
        } else if !line.starts_with("#[") {
            path_attr = None;
        }
    }
}

/// The names that stand for the Baxter lookup, each with the support module that defines it
/// (`None`: `robots.rs`, which nearly every target includes): `robots.rs`'s public items that say
/// Baxter or thesis, less [`MODEL_FREE`], and every function of another support module whose
/// body uses one or a [`PRODUCT_LOOKUPS`] text (until no more are added). A support module's
/// function counts only in the files that include that module, so that `control_support`'s
/// `shoeshine()` is not `tests/lsp.rs`'s. `robots.rs`'s own functions are left out of that
/// closure: its generic lookup (`resolve`, `package_path`) mentions the thesis's file to hide it,
/// and would otherwise make every model a Baxter.
fn lookup_names() -> BTreeMap<String, Option<PathBuf>> {
    let robots = read(&Path::new(ROOT).join("tests/support/robots.rs"));
    let mut names: BTreeMap<String, Option<PathBuf>> = robots
        .lines()
        .filter_map(|l| {
            let l = l.strip_prefix("pub ")?;
            let l = ["fn ", "const ", "use thesis_urdf::"]
                .iter()
                .find_map(|k| l.strip_prefix(k))?;
            let name: String = l
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            Some(name)
        })
        .filter(|n| {
            let lower = n.to_lowercase();
            (lower.contains("baxter") || lower.contains("thesis")) && !MODEL_FREE.contains(&&**n)
        })
        .map(|n| (n, None))
        .collect();
    let mut support = BTreeSet::new();
    for t in targets() {
        modules(&t.file(), &mut support);
    }
    let skip = ["robots.rs", "thesis_urdf.rs"];
    let functions: Vec<(PathBuf, BTreeSet<PathBuf>, String, String)> = support
        .iter()
        .filter(|p| {
            !p.file_name()
                .is_some_and(|f| skip.contains(&&*f.to_string_lossy()))
        })
        .flat_map(|p| {
            let mut seen = BTreeSet::from([p.clone()]);
            modules(p, &mut seen);
            functions(&read(p))
                .into_iter()
                .map(move |(name, body)| (p.clone(), seen.clone(), name, body))
        })
        .collect();
    loop {
        let before = names.len();
        for (module, seen, name, body) in &functions {
            let uses = names
                .iter()
                .any(|(n, m)| m.as_ref().is_none_or(|m| seen.contains(m)) && has_ident(body, n));
            if !names.contains_key(name) && (uses || product_lookup(body).is_some()) {
                names.insert(name.clone(), Some(module.clone()));
            }
        }
        if names.len() == before {
            return names;
        }
    }
}

/// The functions of a module's text, as (name, text up to the next function).
fn functions(text: &str) -> Vec<(String, String)> {
    let starts: Vec<usize> = text
        .match_indices("fn ")
        .map(|(i, _)| i)
        .filter(|&i| i == 0 || text[..i].ends_with(|c: char| c.is_whitespace()))
        .collect();
    starts
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let end = starts.get(k + 1).copied().unwrap_or(text.len());
            let name: String = text[i + 3..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            (name, text[i..end].to_string())
        })
        .collect()
}

fn product_lookup(text: &str) -> Option<&'static str> {
    PRODUCT_LOOKUPS.iter().copied().find(|s| text.contains(s))
}

/// The `.imp` scripts under the crate whose path starts with `prefix`.
fn scripts_under(prefix: &str, all: &[String]) -> Vec<String> {
    all.iter()
        .filter(|s| s.starts_with(prefix))
        .cloned()
        .collect()
}

/// Every `.imp` file in `tasks/` and `tests/ui/`, relative to the crate.
fn all_scripts() -> Vec<String> {
    fn walk(dir: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "imp") {
                out.push(robots::rel(&p));
            }
        }
    }
    let mut out = Vec::new();
    for dir in ["tasks", "tests/ui"] {
        walk(&Path::new(ROOT).join(dir), &mut out);
    }
    out.sort();
    out
}

/// Whether the script `rel`, or one it includes, looks Baxter up thesis-first.
fn script_loads_baxter(rel: &str, seen: &mut BTreeSet<String>) -> bool {
    if !seen.insert(rel.to_string()) {
        return false;
    }
    let path = Path::new(ROOT).join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    product_lookup(&text).is_some()
        || text.lines().any(|l| {
            l.trim()
                .strip_prefix("include \"")
                .and_then(|l| l.split('"').next())
                .is_some_and(|inc| {
                    let dir = Path::new(rel).parent().unwrap_or(Path::new(""));
                    script_loads_baxter(&dir.join(inc).to_string_lossy(), seen)
                })
        })
}

/// The scripts that `text` names (paths or folders under `tasks/` and `tests/ui/`) which look
/// Baxter up thesis-first.
fn baxter_scripts_named(text: &str, all: &[String]) -> BTreeSet<String> {
    let path_char = |c: char| c.is_alphanumeric() || "_./-".contains(c);
    let mut named = BTreeSet::new();
    for root in ["tasks", "tests/ui"] {
        for (i, _) in text.match_indices(root) {
            let before = text[..i].chars().next_back();
            let after = text[i + root.len()..].chars().next();
            // `tasks/...`, `"tasks"`; not `subtasks/` or the word in a comment.
            let path = after == Some('/') || (before == Some('"') && after == Some('"'));
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') || !path {
                continue;
            }
            let prefix: String = text[i..].chars().take_while(|&c| path_char(c)).collect();
            for s in scripts_under(&prefix, all) {
                if script_loads_baxter(&s, &mut BTreeSet::new()) {
                    named.insert(s);
                }
            }
        }
    }
    named
}

/// Why a target's results depend on the Baxter loaded: `Strong` when its own source uses the
/// lookup (it must be listed as `baxter`), `Weak` when it only names a script that loads
/// Baxter thesis-first (listed as `baxter`, or `exempt` with the reason it loads none).
#[derive(Debug)]
enum Uses {
    Strong(String),
    Weak(String),
    None,
}

fn uses(target: &Target, names: &BTreeMap<String, Option<PathBuf>>, scripts: &[String]) -> Uses {
    if target.name == env!("CARGO_CRATE_NAME") {
        // This file names the lookup to scan for it; it loads no model (the probe runs in
        // the first pass only).
        return Uses::None;
    }
    let text = read(&target.file());
    let mut included = BTreeSet::new();
    modules(&target.file(), &mut included);
    let applies = |m: &Option<PathBuf>| m.as_ref().is_none_or(|m| included.contains(m));
    if let Some((n, _)) = names
        .iter()
        .find(|(n, m)| applies(m) && has_ident(&text, n))
    {
        return Uses::Strong(format!("uses `{n}`"));
    }
    if let Some(s) = product_lookup(&text) {
        return Uses::Strong(format!("holds `{s}`"));
    }
    let named = baxter_scripts_named(&text, scripts);
    match named.first() {
        Some(s) => Uses::Weak(format!("names {s}")),
        None => Uses::None,
    }
}

#[test]
fn every_target_that_loads_baxter_is_in_the_second_pass() {
    let list = parse_list();
    let names = lookup_names();
    let scripts = all_scripts();
    let mut problems = Vec::new();
    for t in targets() {
        let listed = list.baxter.contains(&t);
        let exempt = list.exempt.contains_key(&t);
        match uses(&t, &names, &scripts) {
            Uses::Strong(why) if !listed => problems.push(format!(
                "{t} {why} (the Baxter lookup): add `baxter {t}` to {LIST}"
            )),
            Uses::Weak(why) if !listed && !exempt => problems.push(format!(
                "{t} {why}: add `baxter {t}` to {LIST}, or `exempt {t} REASON` if it loads no Baxter"
            )),
            Uses::None if listed || exempt => problems.push(format!(
                "{t} loads no Baxter through the lookup: remove it from {LIST}"
            )),
            _ => {}
        }
        if listed && exempt {
            problems.push(format!("{t} is both `baxter` and `exempt` in {LIST}"));
        }
    }
    assert!(
        problems.is_empty(),
        "{LIST} is out of date:\n{}",
        problems.join("\n")
    );
}

/// The `#[test]` functions after a [`NEEDS_THESIS`] attribute.
fn thesis_tests(text: &str) -> Vec<String> {
    text.match_indices(NEEDS_THESIS)
        .filter_map(|(i, _)| {
            let after = &text[i..];
            let f = after.find("fn ")?;
            Some(
                after[f + 3..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect(),
            )
        })
        .collect()
}

#[test]
fn every_test_that_needs_the_thesis_urdf_is_listed() {
    let list = parse_list();
    let found: BTreeSet<(Target, String)> = targets()
        .into_iter()
        .flat_map(|t| {
            let text = read(&t.file());
            thesis_tests(&text).into_iter().map(move |n| (t.clone(), n))
        })
        .collect();
    let fmt = |s: &BTreeSet<(Target, String)>| {
        s.iter()
            .map(|(t, n)| format!("thesis {t} {n}"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        fmt(&list.thesis),
        fmt(&found),
        "{LIST}'s `thesis` lines (left) must name exactly the tests marked `{NEEDS_THESIS}...\"]` \
         (right), so that scripts/test.sh runs them where the file is found"
    );
    assert!(!found.is_empty(), "the scan found no thesis tests at all");
}

#[test]
fn the_scripts_use_the_list() {
    let test_sh = read(&Path::new(ROOT).join("scripts/test.sh"));
    assert!(
        test_sh.contains(LIST),
        "scripts/test.sh does not read {LIST}"
    );
    let ci = read(&Path::new(ROOT).join(".ci/run"));
    assert!(
        ci.contains("IMP_NO_SHARED=1 bash scripts/test.sh --baxter-only"),
        ".ci/run's second pass is not `IMP_NO_SHARED=1 bash scripts/test.sh --baxter-only`"
    );
}

/// The scan itself: it sees the lookup in the targets that plainly use it, and not in one that
/// plainly does not.
#[test]
fn the_scan_sees_the_lookup() {
    let names = lookup_names();
    for n in ["baxter_urdf", "thesis_baxter", "BAXTER_URIS", "baxter_path"] {
        assert!(names.contains_key(n), "{n} not among {names:?}");
    }
    for n in MODEL_FREE {
        assert!(!names.contains_key(*n), "{n}");
    }
    let scripts = all_scripts();
    let t = |name: &str| Target {
        kind: "test".into(),
        name: name.into(),
    };
    assert!(matches!(
        uses(&t("sim_dynamics"), &names, &scripts),
        Uses::Strong(_)
    ));
    // tests/shoeshine.rs runs tasks/shoeshine.imp, whose included setup names the thesis's URI.
    assert!(!matches!(
        uses(&t("shoeshine"), &names, &scripts),
        Uses::None
    ));
    assert!(matches!(uses(&t("codes"), &names, &scripts), Uses::None));
    assert!(script_loads_baxter(
        "tasks/shoeshine.imp",
        &mut BTreeSet::new()
    ));
    assert!(!script_loads_baxter(
        "tasks/panda_wipe.imp",
        &mut BTreeSet::new()
    ));
    assert!(has_ident("x = baxter_urdf();", "baxter_urdf"));
    assert!(!has_ident("x = hpp_baxter_urdf();", "baxter_urdf"));
    assert!(!has_ident("// the shoeshine on Baxter", "shoeshine"));
    assert!(has_ident("robots::BAXTER_URIS[1]", "BAXTER_URIS"));
}

/// Passes where the thesis's Baxter URDF is on the search path. `scripts/test.sh` runs it to
/// decide whether to run the `thesis` tests of `tests/baxter_dependent.txt`.
#[test]
#[ignore = "a probe for scripts/test.sh: passes where the thesis's Baxter URDF is found"]
fn thesis_urdf_is_found() {
    let found = robots::thesis_baxter();
    assert!(
        found.is_some(),
        "the thesis's Baxter URDF is not on the search path"
    );
}
