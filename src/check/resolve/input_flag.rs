//! Reading `imp run --input NAME=VALUE@TIME` against a checked program's inputs: the name must
//! be an input of the script, the value fit its type (`true`/`false` for a bool, a plain
//! number for a float, a position such as `[0.5, 0, 0.2] m` for a pose) and the time be a
//! duration (`3s`; without `@TIME`, the start of the run).

use super::Resolver;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::Value;
use crate::diagnostics::Diagnostic;

/// The samples the flags give, in the order written, or every problem found.
pub fn read_input_flags(
    program: &Program,
    flags: &[String],
) -> Result<Vec<InputSample>, Vec<Diagnostic>> {
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for flag in flags {
        match read_one(program, flag) {
            Ok(s) => out.push(s),
            Err(d) => errors.push(d),
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}

fn malformed(flag: &str, why: &str, help: &str) -> Diagnostic {
    Diagnostic::error("imp::bad-input-value", format!("`--input {flag}`: {why}"))
        .with_help(help.to_string())
}

fn read_one(program: &Program, flag: &str) -> Result<InputSample, Diagnostic> {
    let Some((name, rest)) = flag.split_once('=') else {
        return Err(malformed(
            flag,
            "expected NAME=VALUE@TIME",
            "as in `--input go=true@3s` or `--input target=[0.5,0,0.2]m@1s`",
        ));
    };
    let name = name.trim();
    let Some(k) = program.inputs.iter().position(|i| i.name.node == name) else {
        let names: Vec<&str> = program
            .inputs
            .iter()
            .map(|i| i.name.node.as_str())
            .collect();
        let help = match super::closest(name, names.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None if names.is_empty() => "the script declares no `input`".to_string(),
            None => format!("the script's inputs: {}", super::quote_list(&names)),
        };
        return Err(Diagnostic::error(
            "imp::unknown-input",
            format!("`--input {flag}`: the script has no input `{name}`"),
        )
        .with_help(help));
    };
    let def = &program.inputs[k];
    let (value, time) = match rest.rsplit_once('@') {
        Some((v, t)) => (v.trim(), Some(t.trim())),
        None => (rest.trim(), None),
    };
    let mut r = Resolver::new(None);
    let t = match time {
        None => 0.0,
        Some(text) => match crate::syntax::parse_expr(text).map(|e| r.eval(&e)) {
            Ok(Value::Num(q)) if q.dim == Dim::TIME && q.v >= 0.0 && q.v.is_finite() => q.v,
            _ => {
                return Err(malformed(
                    flag,
                    &format!("`{text}` is not a time"),
                    "write when the value arrives after `@`, with its unit: `@3s`, `@250ms`",
                ));
            }
        },
    };
    let wrong = |want: &str, example: &str| {
        malformed(
            flag,
            &format!(
                "input `{name}` is a {} input and takes {want}",
                def.kind.word()
            ),
            &format!("as in `--input {name}={example}@1s`"),
        )
        .with_label(def.span, "declared here")
    };
    let value = match def.kind {
        InputKind::Bool => match value {
            "true" | "1" => InputValue::Number(1.0),
            "false" | "0" => InputValue::Number(0.0),
            _ => return Err(wrong("`true` or `false`", "true")),
        },
        InputKind::Float => match crate::syntax::parse_expr(value).map(|e| r.eval(&e)) {
            Ok(Value::Num(q)) if q.dim.is_none() && q.v.is_finite() => InputValue::Number(q.v),
            _ => return Err(wrong("a plain number", "0.5")),
        },
        InputKind::Pose => match crate::syntax::parse_expr(value).map(|e| r.eval(&e)) {
            Ok(Value::Vector(v))
                if v.len() == 3
                    && v.iter().all(|q| {
                        q.v.is_finite() && (q.dim == Dim::LENGTH || (q.v == 0.0 && q.dim.is_none()))
                    }) =>
            {
                InputValue::Position(Value::as_vec3(&v))
            }
            _ => return Err(wrong("a position in the base frame", "[0.5,0,0.2]m")),
        },
    };
    Ok(InputSample {
        input: InputId(k),
        t,
        value,
    })
}
