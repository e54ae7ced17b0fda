//! Script parameters: a `param`'s default, its bounds, and the `--set NAME=VALUE` that replaces
//! it, each value read with the script's own expression evaluator.

use super::Resolver;
use crate::check::program::{Param, num, show};
use crate::check::units::Dim;
use crate::check::value::{Q, Value};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};

/// A number or a vector of numbers, all in one dimension: what a param holds.
struct Numbers {
    values: Vec<f64>,
    vector: bool,
    dim: Dim,
}

impl Numbers {
    /// The numbers of `v`; `Err` names what `v` is instead (or that its entries mix units).
    fn of(v: &Value) -> Result<Numbers, String> {
        let (qs, vector): (&[Q], bool) = match v {
            Value::Num(q) => (std::slice::from_ref(q), false),
            Value::Vector(qs) if !qs.is_empty() => (qs, true),
            other => return Err(other.describe()),
        };
        // Zero is zero in any unit: `[0, 0, 3 cm]` is a length.
        let bare_zero = |q: &Q| q.v == 0.0 && q.dim.is_none();
        let dim = qs
            .iter()
            .find(|q| !bare_zero(q))
            .map_or(Dim::NONE, |q| q.dim);
        if qs.iter().any(|q| q.dim != dim && !bare_zero(q)) {
            return Err("a vector whose entries are in different units".into());
        }
        Ok(Numbers {
            values: qs.iter().map(|q| q.v).collect(),
            vector,
            dim,
        })
    }

    fn value(&self) -> Value {
        let q = |v: f64| Q { v, dim: self.dim };
        if self.vector {
            Value::Vector(self.values.iter().map(|v| q(*v)).collect())
        } else {
            Value::Num(q(self.values[0]))
        }
    }

    /// How a message shows it: `0.1 m`, `[0.45, 0.02] m`, `0.5`.
    fn show(&self) -> String {
        show(&self.values, self.vector, self.dim)
    }

    /// What a message says it is: `a number in m`, `a vector of 2 entries in m`.
    fn kind(&self) -> String {
        let unit = if self.dim.is_none() {
            "without a unit".to_string()
        } else {
            format!("in {}", self.dim)
        };
        if self.vector {
            format!("a vector of {} entries {unit}", self.values.len())
        } else {
            format!("a number {unit}")
        }
    }
}

/// `[LOW, HIGH] UNIT` for a message.
fn show_bounds(b: [f64; 2], dim: Dim) -> String {
    show(&b, true, dim)
}

impl Resolver<'_> {
    /// The `--set NAME=VALUE` pairs the params are read with (a later pair for a name wins).
    pub fn set_params(&mut self, sets: &[(String, String)]) {
        self.sets = sets.to_vec();
        self.sets_used = vec![false; sets.len()];
    }

    /// The params found, with the values the program is built with.
    pub fn params(&self) -> &[Param] {
        &self.params
    }

    /// A `param`'s value: its default `default` (already evaluated), checked against its
    /// bounds, or the `--set` value that replaces it. A default that is no number or vector is
    /// reported and kept as a plain constant.
    pub(super) fn param(
        &mut self,
        l: &ast::LetItem,
        decl: &ast::ParamDecl,
        default: Value,
        span: Span,
    ) -> Value {
        match &default {
            Value::Bad => return default,
            Value::Word(w) => {
                let w = w.clone();
                self.unknown_name(&w, l.value.span);
                return Value::Bad;
            }
            _ => {}
        }
        let name = &l.name.node;
        let numbers = match Numbers::of(&default) {
            Ok(n) => n,
            Err(found) => {
                let d = Diagnostic::error(
                    "imp::bad-param",
                    format!("a param is a number or a vector of numbers, and `{name}` is {found}"),
                )
                .with_label(l.value.span, "not a number or a vector of numbers")
                .with_help(format!(
                    "make it a `let` (which `--set` cannot change), or give a quantity: `param {name} = 0.1 m`"
                ));
                self.push(d);
                return default;
            }
        };
        let bounds = decl
            .bounds
            .as_ref()
            .and_then(|b| self.param_bounds(name, b, numbers.dim));
        if let (Some(b), Some(bs)) = (bounds, &decl.bounds) {
            self.check_bounds(&numbers, b, name, l.value.span, None)
                .map(|d| d.with_label(bs.span, "the bounds"))
                .into_iter()
                .for_each(|d| self.push(d));
        }
        let mut param = Param {
            name: l.name.clone(),
            default: numbers.values.clone(),
            value: numbers.values.clone(),
            vector: numbers.vector,
            dim: numbers.dim,
            set: false,
            bounds,
            span,
        };
        let mut value = default;
        if let Some(k) = self.sets.iter().rposition(|(n, _)| n == name) {
            for (used, (n, _)) in self.sets_used.iter_mut().zip(&self.sets) {
                *used |= n == name;
            }
            let text = self.sets[k].1.clone();
            if let Some(set) = self.set_value(l, &numbers, bounds, &text) {
                value = set.value();
                param.value = set.values;
                param.set = true;
            }
        }
        self.params.push(param);
        value
    }

    /// `in [LOW, HIGH]`: two numbers in the value's dimension, LOW ≤ HIGH; else reported.
    fn param_bounds(&mut self, name: &str, b: &Spanned<Expr>, dim: Dim) -> Option<[f64; 2]> {
        let v = self.eval(b);
        if matches!(v, Value::Bad) {
            return None;
        }
        let bad = |msg: String, label: &str, help: String| {
            Diagnostic::error("imp::bad-param", msg)
                .with_label(b.span, label)
                .with_help(help)
        };
        let d = match Numbers::of(&v) {
            Ok(n) if n.vector && n.values.len() == 2 => {
                if n.dim != dim {
                    bad(
                        format!(
                            "the bounds of `{name}` are {}, its value {}",
                            unit_phrase(n.dim),
                            unit_phrase(dim)
                        ),
                        "bounds in another unit",
                        format!(
                            "write the bounds in the value's unit, as in `in [{}, {}]{}`",
                            num(n.values[0]),
                            num(n.values[1]),
                            if dim.is_none() {
                                String::new()
                            } else {
                                format!(" {dim}")
                            }
                        ),
                    )
                } else if n.values[0] > n.values[1] {
                    bad(
                        format!(
                            "the lower bound of `{name}` is above its upper bound: {}",
                            n.show()
                        ),
                        "lower bound above upper bound",
                        "write the lowest value first: `in [LOW, HIGH]`".into(),
                    )
                } else {
                    return Some([n.values[0], n.values[1]]);
                }
            }
            Ok(n) => bad(
                format!("the bounds of `{name}` are {}, not two numbers", n.kind()),
                "not `[LOW, HIGH]`",
                "write the lowest and highest value allowed: `in [0.1, 1.0]`".into(),
            ),
            Err(found) => bad(
                format!("the bounds of `{name}` are {found}, not two numbers"),
                "not `[LOW, HIGH]`",
                "write the lowest and highest value allowed: `in [0.1, 1.0]`".into(),
            ),
        };
        self.push(d);
        None
    }

    /// `imp::param-out-of-bounds` when an entry of `n` lies outside `b`: of the default, or
    /// (`flag`: the `--set` that gave it) of a `--set` value; the label goes on `at`.
    fn check_bounds(
        &self,
        n: &Numbers,
        b: [f64; 2],
        name: &str,
        at: Span,
        flag: Option<&str>,
    ) -> Option<Diagnostic> {
        let inside = n.values.iter().all(|v| (b[0]..=b[1]).contains(v));
        let bounds = show_bounds(b, n.dim);
        let (message, label) = match flag {
            None => (
                format!(
                    "the default of `{name}`, {}, is outside its bounds {bounds}",
                    n.show()
                ),
                "outside the bounds".to_string(),
            ),
            Some(flag) => (
                format!(
                    "`{flag}`: {} is outside the bounds of `{name}`, {bounds}",
                    n.show()
                ),
                format!("`{name}` is declared here, with bounds {bounds}"),
            ),
        };
        (!inside).then(|| {
            Diagnostic::error("imp::param-out-of-bounds", message)
                .with_label(at, label)
                .with_help(format!(
                    "give a value between {} and {}",
                    show(&b[..1], false, n.dim),
                    show(&b[1..], false, n.dim)
                ))
        })
    }

    /// The `--set` value `text` of param `l`, read as an expression with the script's
    /// evaluator and checked against the default's shape and unit and the bounds; `None` when
    /// it is reported.
    fn set_value(
        &mut self,
        l: &ast::LetItem,
        default: &Numbers,
        bounds: Option<[f64; 2]>,
        text: &str,
    ) -> Option<Numbers> {
        let name = &l.name.node;
        let decl = l.name.span;
        let declared = format!("`{name}` is declared here, default {}", default.show());
        let flag = format!("--set {name}={text}");
        let malformed = |why: String| {
            Diagnostic::error(
                "imp::bad-set-value",
                format!("`{flag}`: the value is not a quantity: {why}"),
            )
            .with_label(decl, declared.clone())
            .with_help(format!(
                "write the value as in the script, with its unit: `--set {name}={}`",
                default.show().replace(' ', "")
            ))
        };
        let expr = match crate::syntax::parse_expr(text.trim()) {
            Ok(e) => e,
            Err(d) => {
                let d = malformed(d.message);
                self.push(d);
                return None;
            }
        };
        // The evaluator's own reports point into the flag's text: keep only their words.
        let n0 = self.diags.len();
        let v = self.eval(&expr);
        let reports: Vec<Diagnostic> = self.diags.drain(n0..).collect();
        let got = match (reports.first(), &v) {
            (Some(r), _) => Err(r.message.clone()),
            (None, Value::Word(w)) => Err(format!("`{w}` is not a value or a constant")),
            (None, v) => Numbers::of(v),
        };
        let got = match got {
            // A plain zero (`--set lift=0`, `[0, 0]`) is zero in the default's unit.
            Ok(n) if n.dim.is_none() && n.values.iter().all(|v| *v == 0.0) => Numbers {
                dim: default.dim,
                ..n
            },
            Ok(n) => n,
            Err(why) => {
                let d = malformed(why);
                self.push(d);
                return None;
            }
        };
        let mismatch = if got.vector != default.vector || got.values.len() != default.values.len() {
            Some("a value of another length")
        } else if got.dim != default.dim {
            Some("a value in another unit")
        } else {
            None
        };
        if let Some(what) = mismatch {
            let d = Diagnostic::error(
                "imp::param-mismatch",
                format!(
                    "`{flag}` gives {}, and `{name}` is {}",
                    got.kind(),
                    default.kind()
                ),
            )
            .with_label(decl, declared)
            .with_help(format!(
                "give {} like its default, {}, not {what}",
                default.kind(),
                default.show()
            ));
            self.push(d);
            return None;
        }
        if let Some(b) = bounds
            && let Some(d) = self.check_bounds(&got, b, name, decl, Some(&flag))
        {
            self.push(d);
            return None;
        }
        Some(got)
    }

    /// Reports each `--set` that named no param: a `let` (which `--set` cannot change), or no
    /// constant at all (with the closest param's name).
    pub(super) fn unused_sets(&mut self) {
        let unused: Vec<(String, String)> = self
            .sets
            .iter()
            .zip(&self.sets_used)
            .filter(|(_, used)| !**used)
            .map(|(s, _)| s.clone())
            .collect();
        let mut reported: Vec<String> = Vec::new();
        for (name, text) in unused {
            // A param whose line did not parse has its syntax error already.
            if reported.contains(&name) || self.broken.contains(&name) {
                continue;
            }
            reported.push(name.clone());
            let flag = format!("--set {name}={text}");
            let d = match self.lets.get(&name) {
                Some((_, at)) => Diagnostic::error(
                    "imp::set-let",
                    format!("`{flag}`: `{name}` is a `let`, which `--set` cannot change"),
                )
                .with_label(*at, "declared with `let`")
                .with_help(format!(
                    "make it a param in the script: `param {name} = ...` instead of `let {name} = ...`"
                )),
                None => {
                    let names: Vec<&str> = self.params.iter().map(|p| p.name.node.as_str()).collect();
                    let help = match super::closest(&name, names.iter().copied()) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None if names.is_empty() => {
                            "the script declares no param: add `param NAME = VALUE` to it".into()
                        }
                        None => format!("the script's params: {}", super::quote_list(&names)),
                    };
                    Diagnostic::error(
                        "imp::unknown-param",
                        format!("`{flag}`: the script has no param `{name}`"),
                    )
                    .with_help(help)
                }
            };
            self.push(d);
        }
    }
}

/// `in m`, `without a unit`: the unit of a value for a message.
fn unit_phrase(dim: Dim) -> String {
    if dim.is_none() {
        "without a unit".into()
    } else {
        format!("in {dim}")
    }
}
