//! The front-door docs stay honest: every ```imp block of README.md and docs/*.md passes
//! `imp check` (or fails with the code it says it fails with), and no page tells the project's
//! development history (sessions, issue numbers, commit hashes).
//!
//! A block is a whole script unless its first line marks it:
//! - `# fragment` (or `# fragment: WHERE IT STANDS`): an excerpt that is not a whole script: it
//!   must parse without a syntax error, unless it elides text with `...`;
//! - `# fails: imp::CODE`: a script that must fail, with that code among its errors.
//!
//! A block naming the thesis's Baxter (`package://baxter_description/urdf/baxter.urdf`) must
//! also name hpp-baxter as a later candidate, and is checked on both models.

#[path = "support/robots.rs"]
mod robots;

use imp::check::{CheckOptions, check_with};
use imp::diagnostics::Diagnostic;
use std::path::{Path, PathBuf};

/// The pages of the front door: README.md, CHANGELOG.md and docs/*.md (not the folders under
/// docs/: drafts and the reproduction's data).
fn pages() -> Vec<PathBuf> {
    let root = robots::crate_dir();
    let mut out = vec![root.join("README.md"), root.join("CHANGELOG.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    out.extend(docs);
    out
}

/// What a block's first line says it is.
#[derive(Debug, PartialEq)]
enum Mark {
    Script,
    Fragment,
    Fails(String),
}

#[derive(Debug)]
struct Block {
    /// `FILE:LINE` of the block's first line (after the fence).
    at: String,
    text: String,
    mark: Mark,
}

/// The ```imp blocks of a Markdown text, with the line each starts on (1-based).
fn imp_blocks(name: &str, text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<(usize, String, Vec<&str>)> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let indent = &line[..line.len() - trimmed.len()];
        match &mut open {
            None => {
                if trimmed.trim_end() == "```imp" {
                    open = Some((i + 2, indent.to_string(), Vec::new()));
                }
            }
            Some((start, ind, lines)) => {
                if trimmed.trim_end() == "```" {
                    let body = lines.join("\n") + "\n";
                    out.push(Block {
                        at: format!("{name}:{start}"),
                        mark: mark_of(&body),
                        text: body,
                    });
                    open = None;
                } else {
                    lines.push(line.strip_prefix(ind.as_str()).unwrap_or(line));
                }
            }
        }
    }
    if let Some((start, _, _)) = open {
        panic!("{name}:{}: a ```imp fence that is never closed", start - 1);
    }
    out
}

fn mark_of(body: &str) -> Mark {
    let first = body.lines().next().unwrap_or("").trim();
    if first == "# fragment" || first.starts_with("# fragment:") {
        Mark::Fragment
    } else if let Some(code) = first.strip_prefix("# fails:") {
        Mark::Fails(code.trim().to_string())
    } else {
        Mark::Script
    }
}

/// `imp check` on a block, as the CLI does it, with the tests' model search path (and `urdf`
/// instead of the script's candidates when given).
fn check_block(block: &Block, dir: &Path, urdf: Option<PathBuf>) -> Vec<Diagnostic> {
    check_with(
        &block.text,
        &CheckOptions {
            file_name: block.at.clone(),
            urdf_override: urdf,
            packages: robots::package_path(),
            base_dir: Some(dir.to_path_buf()),
            ..CheckOptions::default()
        },
    )
    .diagnostics
}

/// One line per diagnostic: code, the page's line and the message.
fn describe(block: &Block, diags: &[Diagnostic]) -> String {
    let (file, first) = block.at.rsplit_once(':').unwrap_or((&block.at, "1"));
    let first: usize = first.parse().unwrap_or(1);
    diags
        .iter()
        .map(|d| {
            let line = d.labels.first().map_or(0, |l| {
                let start = l.span.start as usize;
                let before = block.text.get(..start).unwrap_or(&block.text);
                before.matches('\n').count()
            });
            format!("    {}:{} {} {}", file, first + line, d.code, d.message)
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The problems of one block on one model (`None`: the script's own candidates).
fn block_problems(block: &Block, dir: &Path, urdf: Option<PathBuf>) -> Option<String> {
    let model = urdf
        .as_ref()
        .map_or_else(|| "its URDF candidates".to_string(), |u| robots::rel(u));
    let diags = check_block(block, dir, urdf);
    let errors: Vec<Diagnostic> = diags
        .iter()
        .filter(|d| d.is_error() || d.code == "imp::model-not-found")
        .cloned()
        .collect();
    match &block.mark {
        Mark::Fragment => None,
        Mark::Script if errors.is_empty() => None,
        Mark::Script => Some(format!(
            "{} (on {model}) does not check clean (run `bash scripts/setup.sh` if a model is \
             missing; mark an excerpt `# fragment`):\n{}",
            block.at,
            describe(block, &errors)
        )),
        Mark::Fails(code) if diags.iter().any(|d| d.is_error() && d.code == *code) => None,
        Mark::Fails(code) => Some(format!(
            "{} (on {model}) is marked `# fails: {code}` but gives:\n{}",
            block.at,
            describe(block, &diags)
        )),
    }
}

const THESIS_URI: &str = "package://baxter_description/urdf/baxter.urdf";
const HPP_URI: &str = "package://hpp-baxter/urdf/baxter.urdf";

#[test]
fn every_imp_block_in_the_docs_checks() {
    let mut problems = Vec::new();
    let mut checked = 0;
    let mut fragments = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("a readable page");
        let dir = page.parent().expect("a folder").to_path_buf();
        for block in imp_blocks(&robots::rel(&page), &text) {
            if block.mark == Mark::Fragment {
                // An excerpt still parses, unless it elides text with `...`.
                if !block.text.contains("...") && !block.text.contains('…') {
                    let (_, diags) = imp::syntax::parse(&block.text);
                    if !diags.is_empty() {
                        problems.push(format!(
                            "{} is a fragment that does not parse (elide with `...` if it is \
                             cut):\n{}",
                            block.at,
                            describe(&block, &diags)
                        ));
                    }
                    fragments += 1;
                }
                continue;
            }
            checked += 1;
            let thesis = block.text.contains(THESIS_URI);
            if thesis && !block.text.contains(HPP_URI) {
                problems.push(format!(
                    "{} names the thesis's Baxter only: list `{HPP_URI}` after it, so the \
                     script runs on a fresh machine",
                    block.at
                ));
            }
            problems.extend(block_problems(&block, &dir, None));
            if thesis {
                problems.extend(block_problems(
                    &block,
                    &dir,
                    Some(robots::hpp_baxter_urdf()),
                ));
            }
        }
    }
    assert!(checked > 0, "no ```imp block found in the docs");
    assert!(fragments > 0, "no fragment was parsed");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Development narrative in one line of a page: what was found, if anything.
fn narrative(line: &str) -> Option<String> {
    let lower = line.to_lowercase();
    for phrase in ["work period", "sessions"] {
        if has_word(&lower, phrase) {
            return Some(phrase.to_string());
        }
    }
    for word in ["session", "issue", "issues"] {
        if let Some(hit) = word_then_number(&lower, word) {
            return Some(hit);
        }
    }
    let chars: Vec<char> = line.chars().collect();
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    let mut i = 0;
    while i < chars.len() {
        if !is_word(chars[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && is_word(chars[i]) {
            i += 1;
        }
        let token: String = chars[start..i].iter().collect();
        let before = start.checked_sub(1).map(|k| chars[k]);
        let after: String = chars[i..].iter().take(3).collect();
        // `#12` as an issue reference (not `out#1`, a pass of a repeated phase).
        if before == Some('#')
            && token.chars().all(|c| c.is_ascii_digit())
            && (start < 2 || !is_word(chars[start - 2]))
        {
            return Some(format!("#{token}"));
        }
        // A commit hash: 7-40 hex digits with a digit and a letter; not a `#` colour, and not
        // a truncated identifier as tools print one (`0112befd...`).
        let hex = token.chars().all(|c| c.is_ascii_hexdigit());
        if hex
            && (7..=40).contains(&token.len())
            && token.chars().any(|c| c.is_ascii_digit())
            && token.chars().any(|c| c.is_ascii_alphabetic())
            && before != Some('#')
            && after != "..."
            && !after.starts_with('…')
        {
            return Some(token);
        }
    }
    None
}

/// Whether `phrase` stands in `text` as whole words.
fn has_word(text: &str, phrase: &str) -> bool {
    text.match_indices(phrase).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + phrase.len()..].chars().next();
        !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
            && !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
    })
}

/// `word` as a whole word followed by a number (`session 8`, `issue #12`, `issues 3-5`).
fn word_then_number(text: &str, word: &str) -> Option<String> {
    text.match_indices(word).find_map(|(i, _)| {
        let before = text[..i].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            return None;
        }
        let rest = &text[i + word.len()..];
        let gap = rest.len() - rest.trim_start().len();
        let num = rest.trim_start().trim_start_matches('#');
        let digits: String = num.chars().take_while(char::is_ascii_digit).collect();
        (gap > 0 && !digits.is_empty()).then(|| format!("{word} {digits}"))
    })
}

#[test]
fn narrative_matcher_flags_history_and_spares_product_text() {
    for bad in [
        "measured in session 8 on an idle machine",
        "the figures of sessions 1-7",
        "measured in session 12–14 under load",
        "Sessions: three",
        "the peg jammed (issue 12)",
        "fixed in issue #16",
        "see #16 for the profile",
        "the baseline 8e6cf06, run beside it",
        "against 57f5016 over seeds 0-9",
        "built at a1b2c3d4e5f60718293a4b5c6d7e8f9012345678",
        "what this work period changed",
    ] {
        assert!(narrative(bad).is_some(), "not flagged: {bad}");
    }
    for good in [
        "cargo test --test sim_scene issue_16_a_cloth_particle_sinks_into_a_table",
        "the trace's phase column reads `out#1`, `back#1`, `out#2`",
        "a colour such as #1f77b4 or #ffffff",
        "writer 0112befd... at 192.168.1.20:7412",
        "k_x = 504.0 N/m at 1.332e-15 and 2.33e4, dated 20170901",
        "a session on tasks/shoeshine.imp",
        "this is a bug in the formatter; please report it as an issue",
        "deadbeef without a digit, 1234567 without a letter",
        "# 1. a numbered heading",
    ] {
        assert_eq!(narrative(good), None, "flagged: {good}");
    }
}

#[test]
fn the_docs_tell_no_development_history() {
    let mut found = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("a readable page");
        for (i, line) in text.lines().enumerate() {
            if let Some(hit) = narrative(line) {
                found.push(format!(
                    "{}:{}: `{hit}` in: {line}",
                    robots::rel(&page),
                    i + 1
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "development history in the docs (say what the product does, not how it came \
         about):\n{}",
        found.join("\n")
    );
}

#[test]
fn blocks_and_marks_are_read_from_the_fences() {
    let text = "intro\n```imp\n# fragment\nrobot r\n```\n\n  ```imp\n  # fails: imp::syntax-error\n  let k = 500 N/\n  ```\n```sh\nimp check\n```\n```imp\ntask t { }\n```\n";
    let blocks = imp_blocks("x.md", text);
    assert_eq!(blocks.len(), 3);
    assert_eq!(blocks[0].at, "x.md:3");
    assert_eq!(blocks[0].mark, Mark::Fragment);
    assert_eq!(blocks[1].mark, Mark::Fails("imp::syntax-error".into()));
    assert_eq!(
        blocks[1].text,
        "# fails: imp::syntax-error\nlet k = 500 N/\n"
    );
    assert_eq!(blocks[2].mark, Mark::Script);
    assert_eq!(blocks[2].at, "x.md:15");
}

#[test]
fn a_failing_block_is_reported_with_its_line_and_a_wrong_mark_is_caught() {
    let dir = robots::crate_dir();
    let text = "```imp\n# fails: imp::syntax-error\nlet k = 500 N/\n```\n```imp\nlet k = 500 N/m + 2 s\n```\n```imp\n# fails: imp::unit-mismatch\nlet k = 500 N/\n```\n";
    let blocks = imp_blocks("x.md", text);
    assert_eq!(block_problems(&blocks[0], &dir, None), None);
    let clean = block_problems(&blocks[1], &dir, None).expect("an error is a problem");
    assert!(clean.contains("x.md:6 imp::unit-mismatch"), "{clean}");
    let wrong = block_problems(&blocks[2], &dir, None).expect("the wrong code is a problem");
    assert!(
        wrong.contains("marked `# fails: imp::unit-mismatch`"),
        "{wrong}"
    );
}
