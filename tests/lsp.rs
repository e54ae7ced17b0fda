//! `imp lsp` over stdio (issue 15), driven by a small client: the editor session on
//! tasks/shoeshine.imp, bad input answered with protocol errors, 1,000 random edits each
//! followed by a request that must be answered, and the model cache reading a URDF once.

#[path = "support/lsp_client.rs"]
mod lsp_client;

use lsp_client::Client;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// tasks/shoeshine.imp with the file it includes written in place of its `include` (the
/// session edits and hovers the robot, elements and phases, which live in that file), and the
/// URI of tasks/shoeshine.imp.
fn shoeshine() -> (String, String) {
    let path = Path::new(ROOT).join("tasks/shoeshine.imp");
    let text = std::fs::read_to_string(&path).expect("read");
    let lib = std::fs::read_to_string(Path::new(ROOT).join("tasks/lib/shoeshine_setup.imp"))
        .expect("read the included file");
    let include = "include \"lib/shoeshine_setup.imp\"";
    assert!(
        text.contains(include),
        "shoeshine.imp no longer includes its setup"
    );
    (
        format!("file://{}", path.display()),
        text.replace(include, &lib),
    )
}

/// The LSP position (UTF-16) of the `nth` occurrence of `needle` in `text`, plus `offset` bytes.
fn pos(text: &str, needle: &str, nth: usize, offset: usize) -> Value {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("no {needle} #{nth}"))
        .0
        + offset;
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[..at].matches('\n').count();
    let character: usize = text[line_start..at].chars().map(char::len_utf16).sum();
    json!({"line": line, "character": character})
}

/// The LSP position (UTF-16) of byte `at` of `text` (rounded down to a character).
fn pos_of(text: &str, mut at: usize) -> Value {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[..at].matches('\n').count();
    let character: usize = text[line_start..at].chars().map(char::len_utf16).sum();
    json!({"line": line, "character": character})
}

fn open(c: &mut Client, uri: &str, text: &str) -> Vec<Value> {
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "imp", "version": 1, "text": text}}),
    );
    c.diagnostics(uri)
}

fn change(c: &mut Client, uri: &str, version: i32, start: Value, end: Value, text: &str) {
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": version},
               "contentChanges": [{"range": {"start": start, "end": end}, "text": text}]}),
    );
}

fn errors(diags: &[Value]) -> Vec<&Value> {
    diags.iter().filter(|d| d["severity"] == 1).collect()
}

fn at(uri: &str, p: Value) -> Value {
    json!({"textDocument": {"uri": uri}, "position": p})
}

#[test]
fn issue_15_definition_goes_into_the_included_file() {
    let path = Path::new(ROOT).join("tasks/shoeshine.imp");
    let text = std::fs::read_to_string(&path).expect("read");
    let uri = format!("file://{}", path.display());
    let mut c = Client::start();
    c.initialize();
    let diags = open(&mut c, &uri, &text);
    assert!(errors(&diags).is_empty(), "{diags:?}");
    // `hold_l` in the buffing phase is declared in tasks/lib/shoeshine_setup.imp.
    let d = c.request(
        "textDocument/definition",
        at(&uri, pos(&text, "oscillate hold_l", 0, 11)),
    );
    let loc = &d["result"][0];
    assert!(
        loc["uri"]
            .as_str()
            .is_some_and(|u| u.ends_with("tasks/lib/shoeshine_setup.imp")),
        "{d}"
    );
    let lib = std::fs::read_to_string(Path::new(ROOT).join("tasks/lib/shoeshine_setup.imp"))
        .expect("read");
    assert_eq!(
        loc["range"]["start"],
        pos(&lib, "element hold_l", 0, 8),
        "{d}"
    );
    // On the include itself: the file.
    let d = c.request(
        "textDocument/definition",
        at(&uri, pos(&text, "include \"lib", 0, 10)),
    );
    assert!(
        d["result"]["uri"]
            .as_str()
            .is_some_and(|u| u.ends_with("tasks/lib/shoeshine_setup.imp")),
        "{d}"
    );
    assert_eq!(c.shutdown(), Some(0));
}

#[test]
fn issue_15_lsp_session_on_shoeshine() {
    let (uri, text) = shoeshine();
    let mut c = Client::start();
    let init = c.initialize();
    assert_eq!(
        init["result"]["capabilities"]["hoverProvider"], true,
        "{init}"
    );
    let first = open(&mut c, &uri, &text);
    assert!(errors(&first).is_empty(), "{first:?}");

    // An unknown element in `add`: the error's code and its range, the word itself.
    let word = "tension_r";
    let add = "add tension_l, tension_r";
    let start = pos(&text, add, 0, add.len() - word.len());
    let end = pos(&text, add, 0, add.len());
    change(&mut c, &uri, 2, start.clone(), end.clone(), "tension_x");
    let diags = c.diagnostics(&uri);
    let errs = errors(&diags);
    assert_eq!(errs.len(), 1, "{diags:?}");
    assert_eq!(errs[0]["code"], "imp::unknown-name", "{diags:?}");
    assert_eq!(errs[0]["range"]["start"], start, "{diags:?}");
    assert_eq!(errs[0]["range"]["end"], end, "{diags:?}");
    assert!(
        errs[0]["codeDescription"]["href"]
            .as_str()
            .is_some_and(|h| h.contains("errors.md") || h.contains("lints.md")),
        "{diags:?}"
    );
    // Fixed: the errors are gone and the diagnostics are those of the file as it was.
    change(
        &mut c,
        &uri,
        3,
        start.clone(),
        pos(&text, add, 0, add.len() - word.len() + 9),
        word,
    );
    let fixed = c.diagnostics(&uri);
    assert!(errors(&fixed).is_empty(), "{fixed:?}");
    assert_eq!(fixed.len(), first.len(), "{fixed:?}");

    // Hover a stiffness and a length: SI value and dimension.
    let h = c.request(
        "textDocument/hover",
        at(&uri, pos(&text, "stiffness 40 N/m", 0, 10)),
    );
    let md = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(
        md.contains("**40 N/m**") && md.contains("linear stiffness"),
        "{h}"
    );
    let h = c.request(
        "textDocument/hover",
        at(&uri, pos(&text, "amplitude 7 cm", 0, 10)),
    );
    let md = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(md.contains("**0.07 m**"), "{h}");
    // An element's name: its kind and properties; an allow comment's code: its rule.
    let h = c.request(
        "textDocument/hover",
        at(&uri, pos(&text, "add hold_l", 0, 5)),
    );
    let md = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(
        md.contains("element") && md.contains("`cartesian`") && md.contains("stiffness `kx_free`"),
        "{h}"
    );
    // With the model loaded: the net endpoint stiffness, with the joint spring that is on with it.
    assert!(
        md.contains("k_net = Kx + (J Kq⁻¹ Jᵀ)⁻¹") && md.contains("with `posture_l`"),
        "{h}"
    );
    let h = c.request(
        "textDocument/hover",
        at(&uri, pos(&text, "imp::near-unstable", 0, 6)),
    );
    let md = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(
        md.contains("stability limit") && md.contains("What it does"),
        "{h}"
    );

    // Go to the definition of an element from its use, and find its references.
    let d = c.request(
        "textDocument/definition",
        at(&uri, pos(&text, "add hold_l", 0, 6)),
    );
    let loc = &d["result"][0];
    assert_eq!(
        loc["range"]["start"],
        pos(&text, "element hold_l", 0, 8),
        "{d}"
    );
    let mut p = at(&uri, pos(&text, "add hold_l", 0, 6));
    p["context"] = json!({"includeDeclaration": true});
    let r = c.request("textDocument/references", p);
    let n = text.matches("hold_l").count();
    assert_eq!(r["result"].as_array().map(Vec::len), Some(n), "{r}");

    // Completion after `goto`: the phases.
    let buff = "phase buff for 20 s {";
    let after = pos(&text, buff, 0, buff.len());
    change(
        &mut c,
        &uri,
        4,
        after.clone(),
        after.clone(),
        " when stroke > 1 m goto ",
    );
    let _ = c.diagnostics(&uri);
    let mut cp = after.clone();
    cp["character"] = json!(after["character"].as_u64().unwrap_or(0) + 24);
    let comp = c.request("textDocument/completion", at(&uri, cp));
    let labels: Vec<&str> = comp["result"]
        .as_array()
        .map(|a| a.iter().filter_map(|i| i["label"].as_str()).collect())
        .unwrap_or_default();
    assert!(
        labels.contains(&"home") && labels.contains(&"buff"),
        "{comp}"
    );
    assert!(!labels.contains(&"hold_l"), "{comp}");

    // The outline: the sequence `prepare` with its 7 phases (home .. lower), the task with its
    // own phase `buff`.
    let s = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": &uri}}),
    );
    let symbol = |name: &str| {
        s["result"]
            .as_array()
            .and_then(|a| a.iter().find(|x| x["name"] == name))
            .cloned()
            .unwrap_or_default()
    };
    let children = |v: &Value| v["children"].as_array().map(Vec::len);
    assert_eq!(children(&symbol("prepare")), Some(7), "{s}");
    assert_eq!(symbol("prepare")["detail"], "sequence", "{s}");
    assert_eq!(children(&symbol("shoeshine")), Some(1), "{s}");
    assert_eq!(c.shutdown(), Some(0));
}

#[test]
fn issue_15_lsp_formatting_edits() {
    let mut c = Client::start();
    c.initialize();
    let uri = "file:///tmp/imp-lsp-fmt.imp";
    let _ = open(&mut c, uri, "let  a=5 N/m   # k\n\n\nlet b = [1,2] m\n");
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert_eq!(
        r["result"][0]["newText"], "let a = 5 N/m  # k\n\nlet b = [1, 2] m\n",
        "{r}"
    );
    let uri2 = "file:///tmp/imp-lsp-broken.imp";
    let _ = open(&mut c, uri2, "let a = 5 N/\n");
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri2}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert_eq!(r["error"]["code"], -32803, "{r}");
    assert_eq!(c.shutdown(), Some(0));
}

#[test]
fn issue_15_lsp_bad_input_gets_protocol_errors() {
    let mut c = Client::start();
    let r = c.request("textDocument/hover", json!({}));
    assert_eq!(r["error"]["code"], -32002, "before initialize: {r}");
    c.initialize();
    // Not JSON, then JSON that is no message.
    c.send_raw("{\"jsonrpc\": \"2.0\", \"id\": 99, \"method\": ");
    let e = c
        .wait_for(|m| m["error"]["code"] == -32700)
        .expect("parse error");
    assert_eq!(e["id"], Value::Null);
    c.send_raw("[1, 2]");
    assert!(c.wait_for(|m| m["error"]["code"] == -32600).is_some());
    let r = c.request("imp/noSuchMethod", json!({}));
    assert_eq!(r["error"]["code"], -32601, "{r}");
    let r = c.request("textDocument/hover", json!({"textDocument": 5}));
    assert_eq!(r["error"]["code"], -32602, "{r}");
    let uri = "file:///tmp/imp-lsp-bad.imp";
    let r = c.request(
        "textDocument/hover",
        at(uri, json!({"line": 0, "character": 0})),
    );
    assert_eq!(r["error"]["code"], -32602, "not open: {r}");
    let _ = open(&mut c, uri, "let a = 5 N/m\n");
    // An edit out of range is refused and the document stays as it was.
    change(
        &mut c,
        uri,
        2,
        json!({"line": 7, "character": 0}),
        json!({"line": 7, "character": 3}),
        "x",
    );
    let m = c
        .wait_for(|m| m["method"] == "window/showMessage")
        .expect("message");
    assert!(
        m["params"]["message"]
            .as_str()
            .is_some_and(|s| s.contains("refused")),
        "{m}"
    );
    let r = c.request(
        "textDocument/hover",
        at(uri, json!({"line": 0, "character": 9})),
    );
    assert!(
        r["result"]["contents"]["value"]
            .as_str()
            .is_some_and(|s| s.contains("5 N/m")),
        "{r}"
    );
    let r = c.request(
        "textDocument/hover",
        at(uri, json!({"line": 9, "character": 0})),
    );
    assert_eq!(r["error"]["code"], -32602, "position out of range: {r}");
    // Closed twice.
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": uri}}),
    );
    let _ = c.diagnostics(uri);
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": uri}}),
    );
    let m = c
        .wait_for(|m| m["method"] == "window/showMessage")
        .expect("message");
    assert!(
        m["params"]["message"]
            .as_str()
            .is_some_and(|s| s.contains("not open")),
        "{m}"
    );
    // Still serving.
    let r = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    assert_eq!(r["error"]["code"], -32602, "{r}");
    assert_eq!(c.shutdown(), Some(0));
}

#[test]
fn issue_15_lsp_answers_every_request_through_1000_random_edits() {
    const TEXTS: &[&str] = &[
        "",
        "x",
        " ",
        "\n",
        "{",
        "}",
        "(",
        ")",
        "[",
        "]",
        ",",
        "#",
        "\"",
        "é",
        "😀",
        "-",
        "->",
        "500 N/m",
        "phase",
        "goto ",
        "element e = cartesian(left) { stiffness 1 N/m }\n",
        "task t { phase p for 1 s { } }\n",
        "let",
        "hold_l",
        "\r\n",
        "\t",
        "N/m/",
        "1e999",
    ];
    let (uri, text) = shoeshine();
    let mut c = Client::start();
    c.initialize();
    let _ = open(&mut c, &uri, &text);
    let mut rng = StdRng::seed_from_u64(0x15_2026);
    let methods = [
        "textDocument/hover",
        "textDocument/definition",
        "textDocument/completion",
        "textDocument/references",
        "textDocument/documentSymbol",
        "textDocument/formatting",
        "textDocument/semanticTokens/full",
        "textDocument/semanticTokens/range",
    ];
    let mut answered = 0;
    let mut mirror = text.clone();
    let mut applied = 0;
    for version in 2..1002 {
        // Nine edits in ten inside the text (tracked in `mirror`), one anywhere.
        let inside = rng.random_bool(0.9);
        let t = TEXTS[rng.random_range(0..TEXTS.len())];
        if inside {
            let boundary = |rng: &mut StdRng, m: &str| {
                let mut i = rng.random_range(0..=m.len());
                while !m.is_char_boundary(i) {
                    i -= 1;
                }
                i
            };
            let a = boundary(&mut rng, &mirror);
            let b = boundary(&mut rng, &mirror);
            let (s, e) = (a.min(b), a.max(b).min(a.min(b) + 40));
            let e = (s..=e)
                .rev()
                .find(|&i| mirror.is_char_boundary(i))
                .unwrap_or(s);
            change(
                &mut c,
                &uri,
                version,
                pos_of(&mirror, s),
                pos_of(&mirror, e),
                t,
            );
            mirror.replace_range(s..e, t);
            applied += 1;
        } else {
            let p = |rng: &mut StdRng| json!({"line": rng.random_range(0..400), "character": rng.random_range(0..300)});
            let (a, b) = (p(&mut rng), p(&mut rng));
            change(&mut c, &uri, version, a, b, t);
        }
        let m = methods[rng.random_range(0..methods.len())];
        let mut params = at(&uri, pos_of(&mirror, rng.random_range(0..=mirror.len())));
        params["context"] = json!({"includeDeclaration": true});
        params["options"] = json!({"tabSize": 4, "insertSpaces": true});
        let (a, b) = (
            rng.random_range(0..=mirror.len()),
            rng.random_range(0..=mirror.len()),
        );
        params["range"] =
            json!({"start": pos_of(&mirror, a.min(b)), "end": pos_of(&mirror, a.max(b))});
        let r = c.request(m, params);
        assert!(
            r.get("result").is_some() || r.get("error").is_some(),
            "{m}: {r}"
        );
        assert_ne!(
            r["error"]["code"], -32603,
            "{m} hit a bug: {r}\n-----\n{mirror}\n-----"
        );
        answered += 1;
        // Drop the diagnostics the edits produced; no internal error may be among the messages.
        for msg in c.backlog.drain(..) {
            let text = msg["params"]["message"].as_str().unwrap_or_default();
            assert!(!text.contains("internal error"), "{msg}");
        }
    }
    assert!(applied > 850, "{applied}");
    // The server's text is the mirror: formatting a parsing text, or its refusal, agrees.
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": &uri}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    match imp::fmt::format_source(&mirror) {
        Ok(f) if f == mirror => assert_eq!(r["result"], json!([]), "{r}"),
        Ok(f) => assert_eq!(r["result"][0]["newText"], f, "{r}"),
        Err(_) => assert!(r.get("error").is_some(), "{r}"),
    }
    assert_eq!(answered, 1000);
    assert_eq!(c.shutdown(), Some(0));
}

#[test]
fn issue_15_model_cache_reads_a_urdf_once_and_again_when_it_changes() {
    use imp::check::model_cache::ModelCache;
    use imp::check::{CheckOptions, check_with};
    let dir = std::env::temp_dir().join(format!("imp-lsp-cache-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let urdf = dir.join("r.urdf");
    let model =
        std::fs::read_to_string(Path::new(ROOT).join("tests/models/planar3.urdf")).expect("urdf");
    std::fs::write(&urdf, &model).expect("write");
    let script = "robot r = urdf(\"r.urdf\") { arm a = chain(base -> tip) }\n";
    let cache = ModelCache::default();
    let opts = CheckOptions {
        file_name: "t.imp".into(),
        base_dir: Some(dir.clone()),
        models: Some(cache.clone()),
        ..CheckOptions::default()
    };
    let r1 = check_with(script, &opts);
    assert!(r1.model.is_some(), "{:#?}", r1.diagnostics);
    let _ = check_with(script, &opts);
    let _ = check_with(script, &opts);
    assert_eq!(cache.loads(), 1);
    // The file changes (another size): read again.
    std::fs::write(&urdf, format!("{model}\n<!-- changed -->\n")).expect("write");
    let r2 = check_with(script, &opts);
    assert!(r2.model.is_some());
    assert_eq!(cache.loads(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The labels of a completion reply.
fn labels(comp: &Value) -> Vec<&str> {
    comp["result"]
        .as_array()
        .map(|a| a.iter().filter_map(|i| i["label"].as_str()).collect())
        .unwrap_or_default()
}

#[test]
fn completion_offers_every_construct() {
    let (uri, mut text) = shoeshine();
    // A blank line in the buffing phase, one after `limit`, one after `run`, and a probe.
    let buff = "phase buff for 20 s {\n";
    let at_buff = text.find(buff).expect("buff") + buff.len();
    text.insert_str(at_buff, "        \n");
    let in_phase = at_buff + 8;
    let task = "task shoeshine {\n";
    let at_task = text.find(task).expect("task") + task.len();
    text.insert_str(at_task, "    limit \n    run \n");
    let after_limit = at_task + "    limit ".len();
    let after_run = at_task + "    limit \n    run ".len();
    text.push_str("probe extra = \n");
    let after_probe = text.len() - 1;
    let mut c = Client::start();
    c.initialize();
    let _ = open(&mut c, &uri, &text);
    let complete = |c: &mut Client, at_byte: usize| {
        c.request("textDocument/completion", at(&uri, pos_of(&text, at_byte)))
    };
    // In a phase: every item keyword, task entry and phase statement, the new ones too.
    let comp = complete(&mut c, in_phase);
    let got = labels(&comp);
    for w in [
        "let",
        "element",
        "sequence",
        "include",
        "phase",
        "run",
        "repeat",
        "add",
        "move",
        "oscillate",
        "spiral",
        "lissajous",
        "radius",
        "turns",
        "when",
        "on",
        "then",
        "goto",
        "amplitude",
        "cartesian",
        "tip_force",
        "diag",
        "hold_l",
        "home",
    ] {
        assert!(got.contains(&w), "no `{w}` in {got:?}");
    }
    // Each keyword once, with its category.
    let spiral: Vec<&Value> = comp["result"]
        .as_array()
        .map(|a| a.iter().filter(|i| i["label"] == "spiral").collect())
        .unwrap_or_default();
    assert_eq!(spiral.len(), 1, "{spiral:?}");
    assert_eq!(spiral[0]["detail"], "phase statement", "{spiral:?}");
    let limit_n = got.iter().filter(|l| **l == "limit").count();
    assert_eq!(limit_n, 1, "{got:?}");
    // After `limit`: the limit kinds; after `run`: the sequences; after `probe NAME =`: probes.
    let got = labels(&complete(&mut c, after_limit)).join(" ");
    assert_eq!(
        got,
        "force torque joint_torque joint_torque_rate force_rate"
    );
    assert_eq!(labels(&complete(&mut c, after_run)), vec!["prepare"]);
    let comp = complete(&mut c, after_probe);
    let got = labels(&comp);
    assert!(
        got.contains(&"tip_force") && got.contains(&"tension") && !got.contains(&"diag"),
        "{got:?}"
    );
    // In an element's body: its kind's properties; after a number: units.
    let stiff = "stiffness 40 N/m";
    let at_stiff = text.find(stiff).expect("stiffness");
    let comp = complete(&mut c, at_stiff);
    let got = labels(&comp);
    assert!(
        got.contains(&"stiffness") && got.contains(&"damping"),
        "{got:?}"
    );
    let comp = complete(&mut c, at_stiff + "stiffness 40 ".len());
    let got = labels(&comp);
    assert!(
        got.contains(&"N/m") && got.contains(&"kHz") && got.contains(&"deg"),
        "{got:?}"
    );
    assert_eq!(c.shutdown(), Some(0));
}

/// The semantic tokens of a reply, decoded: `(line, character, text, type, modifiers)`.
fn decode<'t>(
    text: &'t str,
    reply: &Value,
    types: &[String],
    mods: &[String],
) -> Vec<(u64, u64, &'t str, String, Vec<String>)> {
    let data: Vec<u64> = reply["result"]["data"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_u64).collect())
        .unwrap_or_default();
    assert_eq!(data.len() % 5, 0, "{reply}");
    let lines: Vec<&str> = text.lines().collect();
    let (mut line, mut col) = (0, 0);
    let mut out = Vec::new();
    for t in data.chunks(5) {
        if t[0] > 0 {
            col = 0;
        }
        line += t[0];
        col += t[1];
        // Columns and lengths count UTF-16 units.
        let l = lines[line as usize];
        let (mut units, mut start, mut end) = (0u64, l.len(), l.len());
        for (i, ch) in l.char_indices() {
            if units == col {
                start = i;
            }
            if units == col + t[2] {
                end = i;
            }
            units += ch.len_utf16() as u64;
        }
        let word = &l[start..end];
        let m = (0..mods.len())
            .filter(|b| t[4] & (1 << b) != 0)
            .map(|b| mods[b].clone())
            .collect();
        out.push((line, col, word, types[t[3] as usize].clone(), m));
    }
    out
}

#[test]
fn semantic_tokens_classify_shoeshine() {
    let (uri, text) = shoeshine();
    let mut c = Client::start();
    let init = c.initialize();
    let legend = &init["result"]["capabilities"]["semanticTokensProvider"]["legend"];
    let names = |k: &str| -> Vec<String> {
        legend[k]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    };
    let (types, mods) = (names("tokenTypes"), names("tokenModifiers"));
    assert!(
        types.contains(&"keyword".into()) && mods.contains(&"declaration".into()),
        "{init}"
    );
    let _ = open(&mut c, &uri, &text);
    let r = c.request(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": &uri}}),
    );
    let toks = decode(&text, &r, &types, &mods);
    assert!(toks.len() > 500, "{}", toks.len());
    let find = |needle: &str, nth: usize, offset: usize| {
        let p = pos(&text, needle, nth, offset);
        let (l, ch) = (p["line"].as_u64(), p["character"].as_u64());
        toks.iter()
            .find(|t| Some(t.0) == l && Some(t.1) == ch)
            .cloned()
            .unwrap_or_else(|| panic!("no token at {needle} #{nth} +{offset}: {p}"))
    };
    const DECL: &[&str] = &["declaration", "definition"];
    // (needle, offset into it, the token's text, type, modifiers)
    let expected: &[(&str, usize, &str, &str, &[&str])] = &[
        ("phase buff", 0, "phase", "keyword", &[]),
        ("phase buff", 6, "buff", "enumMember", DECL),
        ("element hold_l", 0, "element", "keyword", &[]),
        ("element hold_l", 8, "hold_l", "variable", DECL),
        ("oscillate hold_l", 10, "hold_l", "variable", &[]),
        ("oscillate hold_l", 0, "oscillate", "keyword", &[]),
        ("hold_l.reference", 7, "reference", "property", &[]),
        ("stiffness 40 N/m", 0, "stiffness", "property", &[]),
        ("stiffness 40 N/m", 10, "40", "number", &[]),
        ("stiffness 40 N/m", 13, "N/m", "unit", &[]),
        ("run prepare", 0, "run", "keyword", &[]),
        ("run prepare", 4, "prepare", "function", &[]),
        ("sequence prepare", 9, "prepare", "function", DECL),
        (
            "\"package://baxter",
            0,
            "\"package://baxter_description/urdf/baxter.urdf\"",
            "string",
            &[],
        ),
        (
            "# Two-arm",
            0,
            "# Two-arm shoe shining with a cloth (thesis Ch. 5.2).",
            "comment",
            &[],
        ),
        ("limit force", 6, "force", "enumMember", &[]),
        ("sum(left)", 0, "sum", "function", &[]),
        ("task shoeshine", 5, "shoeshine", "namespace", DECL),
    ];
    for &(needle, offset, word, ty, m) in expected {
        let t = find(needle, 0, offset);
        assert_eq!((t.2, t.3.as_str()), (word, ty), "{needle}: {t:?}");
        assert_eq!(t.4, m, "{needle}: {t:?}");
    }
    // The range request: only the tokens of the buffing phase's first line.
    let first = pos(&text, "oscillate hold_l", 0, 0);
    let mut end = first.clone();
    let line_end = text[text.find("oscillate hold_l").unwrap_or(0)..]
        .find('\n')
        .unwrap_or(0);
    end["character"] = json!(first["character"].as_u64().unwrap_or(0) + line_end as u64);
    let r = c.request(
        "textDocument/semanticTokens/range",
        json!({"textDocument": {"uri": &uri}, "range": {"start": first, "end": end}}),
    );
    let ranged = decode(&text, &r, &types, &mods);
    let words: Vec<&str> = ranged.iter().map(|t| t.2).collect();
    assert_eq!(
        words,
        [
            "oscillate",
            "hold_l",
            "reference",
            "hold_r",
            "reference",
            "amplitude",
            "7",
            "cm",
            "at",
            "1.25",
            "Hz"
        ],
        "{ranged:?}"
    );
    assert_eq!(c.shutdown(), Some(0));
}

/// A script's params in the editor: hover shows the default and bounds, completion and the
/// outline carry them with their default.
#[test]
fn params_in_hover_completion_and_outline() {
    let path = Path::new(ROOT).join("tests/ui/ok/params.imp");
    let text = std::fs::read_to_string(&path).expect("fixture");
    let uri = format!("file://{}", path.display());
    let mut c = Client::start();
    c.initialize();
    let diags = open(&mut c, &uri, &text);
    assert!(errors(&diags).is_empty(), "{diags:?}");
    let hover = |c: &mut Client, needle: &str, offset: usize| {
        let h = c.request(
            "textDocument/hover",
            at(&uri, pos(&text, needle, 0, offset)),
        );
        h["result"]["contents"]["value"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    };
    // On a use of the param and on its declaration.
    let md = hover(&mut c, "diag(k, k", 5);
    assert!(md.contains("**param** `k`"), "{md}");
    assert!(
        md.contains("default `300 N/m`, bounds `[50, 1000] N/m`") && md.contains("--set k="),
        "{md}"
    );
    let md = hover(&mut c, "param lift", 7);
    assert!(
        md.contains("default `[0, 0, 3 cm]`") && !md.contains("bounds"),
        "{md}"
    );
    // `param` the keyword, and `param` the constant.
    let md = hover(&mut c, "let param", 5);
    assert!(md.contains("constant") && !md.contains("default `"), "{md}");
    // Completion in a phase offers the params with their default.
    let phase = "add hold\n";
    let in_phase = text.find(phase).expect("phase") + phase.len();
    let comp = c.request("textDocument/completion", at(&uri, pos_of(&text, in_phase)));
    let items = comp["result"].as_array().expect("items");
    let k = items.iter().find(|i| i["label"] == "k").expect("k offered");
    assert_eq!(
        k["detail"], "param, default 300 N/m in [50, 1000] N/m",
        "{k}"
    );
    assert!(
        items
            .iter()
            .any(|i| i["label"] == "param" && i["kind"] == 14),
        "the keyword"
    );
    // The outline: each param, with its default.
    let s = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": &uri}}),
    );
    let lift = s["result"]
        .as_array()
        .and_then(|a| a.iter().find(|x| x["name"] == "lift"))
        .cloned()
        .unwrap_or_default();
    assert_eq!(lift["detail"], "param, default [0, 0, 3 cm]", "{s}");
    assert_eq!(lift["kind"], 7, "a property: {s}");
    assert_eq!(c.shutdown(), Some(0));
}
