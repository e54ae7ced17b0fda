//! Hover text: a quantity's SI value and dimension, a declared name's kind, properties and
//! uses, and a lint code's rule (in an `# allow(...)` comment or anywhere it is written).

use super::names::{self, DefKind};
use super::state::Doc;
use crate::check::units::parse_unit;
use crate::syntax::ast::Item;

/// The Markdown shown when hovering byte `at` of `doc`, and the byte range it is about.
pub fn hover(doc: &Doc, at: usize) -> Option<(String, (usize, usize))> {
    lint_code(&doc.text, at)
        .or_else(|| quantity(&doc.text, at))
        .or_else(|| name(doc, at))
}

/// A lint or error code such as `imp::near-unstable` under the cursor.
fn lint_code(text: &str, at: usize) -> Option<(String, (usize, usize))> {
    let is_code = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == ':';
    let start = names::after_last(&text[..at], |c| !is_code(c));
    let end = text[at..]
        .find(|c: char| !is_code(c))
        .map_or(text.len(), |i| at + i);
    let code = text.get(start..end)?;
    if !code.starts_with("imp::") {
        return None;
    }
    let docs = include_str!("../../docs/lints.md");
    let (summary, section) = match crate::check::lints::ALL.iter().find(|l| l.code == code) {
        Some(l) => (
            format!("**`{code}`** ({}): {}", l.severity.as_str(), l.summary),
            doc_section(docs, code),
        ),
        None => {
            let c = crate::diagnostics::codes::ALL
                .iter()
                .find(|c| c.code == code)?;
            (format!("**`{code}`**: {}", c.meaning), None)
        }
    };
    let mut md = summary;
    if let Some(s) = section {
        md.push_str("\n\n");
        md.push_str(&s);
    }
    md.push_str(&format!(
        "\n\n[docs]({})",
        super::diagnostics::docs_link(code)
    ));
    Some((md, (start, end)))
}

/// The section `## \`code\`` of docs/lints.md, up to the next heading.
fn doc_section(docs: &str, code: &str) -> Option<String> {
    let head = format!("## `{code}`");
    let start = docs.find(&head)? + head.len();
    let rest = &docs[start..];
    let end = rest.find("\n## ").unwrap_or(rest.len());
    Some(rest[..end].trim().to_string())
}

/// A number with a unit (`500 N/m`), or a vector with one (`[0.8, 0, 0.2] m`), under the cursor.
fn quantity(text: &str, at: usize) -> Option<(String, (usize, usize))> {
    let (ws, we) = token_at(text, at)?;
    let tok = &text[ws..we];
    // The number: the token itself, or the one before a unit.
    let (ns, ne) = if tok.starts_with(|c: char| c.is_ascii_digit()) {
        (ws, we)
    } else {
        let before = text[..ws].trim_end_matches(' ');
        let s = names::after_last(before, |c| !(c.is_ascii_alphanumeric() || c == '.'));
        if !before[s..].starts_with(|c: char| c.is_ascii_digit()) {
            return vector_at(text, at);
        }
        (s, before.len())
    };
    let value: f64 = text[ns..ne].parse().ok()?;
    let after = &text[ne..];
    let gap = after.len() - after.trim_start_matches(' ').len();
    let unit_at = (gap > 0).then(|| token_at(text, ne + gap)).flatten();
    let unit = unit_at
        .and_then(|(us, ue)| text.get(us..ue).map(|u| (u, ue)))
        .filter(|(u, _)| !u.starts_with(|c: char| c.is_ascii_digit()));
    match unit.map(|(u, ue)| (u, ue, parse_unit(u))) {
        Some((u, ue, Ok((scale, dim)))) => Some((
            format!(
                "`{} {u}` = **{}** (SI), dimension {}",
                &text[ns..ne],
                si(value * scale, &dim.to_string()),
                dim_name(&dim.to_string())
            ),
            (ns, ue),
        )),
        _ => vector_at(text, at).or(Some((
            format!("`{}`: a plain number, {value}", &text[ns..ne]),
            (ns, ne),
        ))),
    }
}

/// A vector `[..] UNIT` around the cursor: each entry in SI.
fn vector_at(text: &str, at: usize) -> Option<(String, (usize, usize))> {
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let open = line_start + text[line_start..at].rfind('[')?;
    let close = open + text[open..].find(']')?;
    if close < at {
        return None;
    }
    let after = text[close + 1..].trim_start_matches(' ');
    let ue = after
        .find(|c: char| c.is_whitespace() || c == ',' || c == ')' || c == '#')
        .unwrap_or(after.len());
    let unit = &after[..ue];
    let (scale, dim) = parse_unit(unit).ok()?;
    let entries: Option<Vec<f64>> = text[open + 1..close]
        .split(',')
        .map(|e| e.trim().parse::<f64>().ok().map(|v| v * scale))
        .collect();
    let entries = entries?;
    let dim_s = dim.to_string();
    let list: Vec<String> = entries.iter().map(|v| format!("{v}")).collect();
    let end = close + 1 + (text[close + 1..].len() - after.len()) + ue;
    Some((
        format!(
            "`[{}] {unit}` = **[{}] {}** (SI), dimension {}",
            text[open + 1..close].trim(),
            list.join(", "),
            dim_s,
            dim_name(&dim_s)
        ),
        (open, end),
    ))
}

fn si(v: f64, dim: &str) -> String {
    if dim == "no unit" {
        format!("{v}")
    } else {
        format!("{v} {dim}")
    }
}

/// A word for the common dimensions.
fn dim_name(dim: &str) -> String {
    let name = match dim {
        "N/m" => "linear stiffness",
        "Nm/rad" => "rotational stiffness",
        "Ns/m" => "linear damping",
        "Nms/rad" => "rotational damping",
        "m" => "length",
        "rad" => "angle",
        "s" => "time",
        "Hz" => "frequency",
        "N" => "force",
        "Nm" => "torque",
        "kg" => "mass",
        "kg*m^2" => "moment of inertia",
        "m/s" => "speed",
        "no unit" => "dimensionless",
        _ => return format!("`{dim}`"),
    };
    format!("`{dim}` ({name})")
}

/// The run of unit/number characters at `at` (`N/m`, `kg*m^2`, `0.5`).
fn token_at(text: &str, at: usize) -> Option<(usize, usize)> {
    let ok = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '*' | '^' | '·');
    let at = at.min(text.len());
    let s = names::after_last(&text[..at], |c| !ok(c));
    let e = text[at..]
        .find(|c: char| !ok(c))
        .map_or(text.len(), |i| at + i);
    (s < e).then_some((s, e))
}

/// A declared name under the cursor: what it is, how it is set and where it is used.
fn name(doc: &Doc, at: usize) -> Option<(String, (usize, usize))> {
    let (s, e) = names::word_at(&doc.text, at)?;
    let word = &doc.text[s..e];
    let defs = names::definitions(&doc.ast);
    let def = defs.iter().find(|d| d.name == word)?;
    let decl = doc
        .text
        .get(def.full_span.start as usize..def.full_span.end as usize)
        .unwrap_or("");
    let mut md = format!("**{}** `{word}`", def.kind.word());
    if def.kind == DefKind::Element
        && let Some(e) = doc.ast.items.iter().find_map(|i| match &i.node {
            Item::Element(el) if el.name.node == word => Some(el),
            _ => None,
        })
    {
        md.push_str(&format!(" of kind `{}`", e.kind.node));
        for p in &e.props {
            let value = doc
                .text
                .get(p.value.span.start as usize..p.value.span.end as usize)
                .unwrap_or("");
            md.push_str(&format!("\n- {} `{}`", p.name.node, value));
            if let Some(l) = defs
                .iter()
                .find(|d| d.kind == DefKind::Let && d.name == value)
            {
                let t = doc
                    .text
                    .get(l.full_span.start as usize..l.full_span.end as usize)
                    .unwrap_or("");
                md.push_str(&format!(" (`{}`)", one_line(t)));
            }
        }
        if let Some(k) = super::stiffness::k_net(doc, word) {
            md.push_str(&format!("\n\n{k}"));
        }
    } else {
        let first = one_line(decl);
        md.push_str(&format!("\n```imp\n{first}\n```"));
    }
    if def.kind == DefKind::ScriptParam
        && let Some((default, bounds)) = names::param_default(&doc.ast, &doc.text, word)
    {
        md.push_str(&format!("\n\ndefault `{default}`"));
        if let Some(b) = bounds {
            md.push_str(&format!(", bounds `{b}`"));
        }
        md.push_str(&format!("; set it with `--set {word}=VALUE`"));
    }
    let uses: Vec<usize> = names::occurrences(&doc.text, word)
        .into_iter()
        .filter(|&(s, _)| s != def.name_span.start as usize)
        .map(|(s, _)| crate::span::line_col(&doc.text, s).0)
        .collect();
    let lines: Vec<String> = uses.iter().map(|l| l.to_string()).collect();
    md.push_str(&format!(
        "\n\n{} reference(s){}",
        uses.len(),
        if lines.is_empty() {
            String::new()
        } else {
            format!(", on line(s) {}", lines.join(", "))
        }
    ));
    Some((md, (s, e)))
}

/// The first line of a declaration, trimmed, with `…` when it goes on.
fn one_line(t: &str) -> String {
    let mut lines = t.lines();
    let first = lines.next().unwrap_or("").trim().to_string();
    if lines.next().is_some() {
        format!("{first} …")
    } else {
        first
    }
}
