//! The `--grid` and `--vary` texts of `imp sweep`, read and checked against the script's params
//! before any run: names, units, bounds and distributions.

use crate::check::program::Param;
use crate::check::units::{Dim, parse_unit};
use crate::diagnostics::Diagnostic;

/// One swept number: a scalar param, or one entry `NAME[i]` of a vector param.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The param's name.
    pub name: String,
    /// The entry of a vector param (`hole_offset[0]`).
    pub index: Option<usize>,
    pub dim: Dim,
    pub bounds: Option<[f64; 2]>,
    /// The param's default (SI), which the entries a sweep leaves alone keep.
    pub default: Vec<f64>,
}

impl Target {
    /// `k_press`, `hole_offset[0]`: the runs.csv column.
    pub fn label(&self) -> String {
        match self.index {
            Some(i) => format!("{}[{i}]", self.name),
            None => self.name.clone(),
        }
    }

    /// The param's unit for a message, or `None` for a plain number.
    pub fn unit(&self) -> Option<String> {
        (!self.dim.is_none()).then(|| self.dim.to_string())
    }

    /// Whether `v` lies within the param's bounds (true without bounds).
    pub fn within(&self, v: f64) -> bool {
        self.bounds.is_none_or(|[lo, hi]| (lo..=hi).contains(&v))
    }
}

/// A Monte Carlo distribution, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dist {
    Uniform(f64, f64),
    Normal(f64, f64),
}

/// `--grid NAME=LO..HI step S`: the values of one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub target: Target,
    pub values: Vec<f64>,
}

/// `--vary NAME ~ DIST`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub target: Target,
    pub dist: Dist,
}

/// What a sweep varies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Spec {
    pub grid: Vec<Axis>,
    pub vary: Vec<Vary>,
}

impl Spec {
    /// Every swept number: the grid's axes, then the varied ones.
    pub fn targets(&self) -> Vec<&Target> {
        let g = self.grid.iter().map(|a| &a.target);
        g.chain(self.vary.iter().map(|v| &v.target)).collect()
    }

    /// The number of grid cells (1 without a grid).
    pub fn cells(&self) -> usize {
        self.grid.iter().map(|a| a.values.len()).product()
    }
}

/// The most grid cells a sweep may have.
const MAX_CELLS: usize = 1_000_000;

fn bad(flag: &str, text: &str, why: impl std::fmt::Display, help: &str) -> Diagnostic {
    Diagnostic::error("imp::sweep-bad-spec", format!("`{flag} '{text}'`: {why}")).with_help(help)
}

const GRID_HELP: &str = "write `--grid 'NAME=LOW..HIGH step STEP'` (`--grid 'k=400 N/m..1200 N/m step 200 N/m'`) or a list `--grid 'NAME=A, B, C'`";
const VARY_HELP: &str = "write `--vary 'NAME ~ uniform(LOW, HIGH)'` or `--vary 'NAME ~ normal(MEAN, SIGMA)'`, in the param's unit";

/// Reads the `--grid` and `--vary` texts against the script's `params`.
pub fn parse(grid: &[String], vary: &[String], params: &[Param]) -> Result<Spec, Diagnostic> {
    let mut spec = Spec::default();
    for text in grid {
        let (name, rest) = text
            .split_once('=')
            .ok_or_else(|| bad("--grid", text, "no `=` after the param's name", GRID_HELP))?;
        let target = target("--grid", name.trim(), params)?;
        let values = grid_values(text, rest, &target)?;
        spec.grid.push(Axis { target, values });
    }
    for text in vary {
        let (name, rest) = text
            .split_once('~')
            .ok_or_else(|| bad("--vary", text, "no `~` after the param's name", VARY_HELP))?;
        let target = target("--vary", name.trim(), params)?;
        let dist = distribution(text, rest.trim(), &target)?;
        spec.vary.push(Vary { target, dist });
    }
    let labels: Vec<String> = spec.targets().iter().map(|t| t.label()).collect();
    for (i, l) in labels.iter().enumerate() {
        if labels[..i].contains(l) {
            return Err(
                Diagnostic::error("imp::sweep-bad-spec", format!("`{l}` is swept twice"))
                    .with_help("give each param one `--grid` or one `--vary`"),
            );
        }
    }
    if spec
        .grid
        .iter()
        .map(|a| a.values.len())
        .try_fold(1usize, usize::checked_mul)
        .is_none_or(|n| n > MAX_CELLS)
    {
        return Err(Diagnostic::error(
            "imp::sweep-bad-spec",
            format!("the grid has more than {MAX_CELLS} cells"),
        )
        .with_help("use a coarser step, or `--vary` for the finer params"));
    }
    Ok(spec)
}

/// The param (or vector entry) `name` names.
fn target(flag: &str, name: &str, params: &[Param]) -> Result<Target, Diagnostic> {
    let (base, index) = match name.strip_suffix(']').and_then(|n| n.split_once('[')) {
        Some((b, i)) => {
            let i = i.trim().parse::<usize>().map_err(|_| {
                Diagnostic::error(
                    "imp::sweep-bad-spec",
                    format!("`{flag}`: `{name}` has no entry number in its brackets"),
                )
                .with_help("name an entry of a vector param from 0: `hole_offset[0]`")
            })?;
            (b.trim(), Some(i))
        }
        None => (name, None),
    };
    let Some(p) = params.iter().find(|p| p.name.node == base) else {
        let names: Vec<&str> = params.iter().map(|p| p.name.node.as_str()).collect();
        let help = match crate::syntax::names::closest(base, names.iter().copied()) {
            Some(c) => format!("did you mean `{c}`?"),
            None if names.is_empty() => {
                "the script declares no param: add `param NAME = VALUE` to it".into()
            }
            None => format!("the script's params: {}", names.join(", ")),
        };
        return Err(Diagnostic::error(
            "imp::sweep-unknown-param",
            format!("`{flag}` names `{base}`, which is no param of the script"),
        )
        .with_help(help));
    };
    match (p.vector, index) {
        (true, None) => {
            return Err(Diagnostic::error(
                "imp::sweep-bad-spec",
                format!(
                    "`{flag}`: `{base}` is a vector of {} entries",
                    p.value.len()
                ),
            )
            .with_help(format!("sweep one entry at a time: `{base}[0]`")));
        }
        (false, Some(_)) => {
            return Err(Diagnostic::error(
                "imp::sweep-bad-spec",
                format!("`{flag}`: `{base}` is a number, not a vector"),
            )
            .with_help(format!("name it without brackets: `{base}`")));
        }
        (true, Some(i)) if i >= p.value.len() => {
            return Err(Diagnostic::error(
                "imp::sweep-bad-spec",
                format!(
                    "`{flag}`: `{base}` has {} entries, so `{name}` is past its end",
                    p.value.len()
                ),
            )
            .with_help(format!("entries count from 0 to {}", p.value.len() - 1)));
        }
        _ => {}
    }
    Ok(Target {
        name: base.to_string(),
        index,
        dim: p.dim,
        bounds: p.bounds,
        default: p.default.clone(),
    })
}

/// A number with an optional unit (`400 N/m`, `-4 mm`, `0.5`), in SI with its dimension.
pub fn quantity(text: &str) -> Result<(f64, Dim), String> {
    let t = text.trim();
    let end = (1..=t.len())
        .rev()
        .filter(|&e| t.is_char_boundary(e))
        .find(|&e| t[..e].trim().parse::<f64>().is_ok_and(f64::is_finite))
        .ok_or_else(|| format!("`{t}` is not a number with a unit"))?;
    let v: f64 = t[..end].trim().parse().map_err(|_| format!("`{t}`"))?;
    let unit = t[end..].trim();
    if unit.is_empty() {
        return Ok((v, Dim::NONE));
    }
    let (scale, dim) = parse_unit(unit)?;
    Ok((v * scale, dim))
}

/// `text`'s quantity in `target`'s unit, or the error saying why not.
fn in_unit(flag: &str, whole: &str, text: &str, target: &Target) -> Result<f64, Diagnostic> {
    let (v, dim) = quantity(text).map_err(|e| {
        bad(
            flag,
            whole,
            e,
            if flag == "--grid" {
                GRID_HELP
            } else {
                VARY_HELP
            },
        )
    })?;
    if dim == target.dim || (v == 0.0 && dim.is_none()) {
        return Ok(v);
    }
    let want = target
        .unit()
        .map_or("without a unit".into(), |u| format!("in {u}"));
    let got = if dim.is_none() {
        "has no unit".to_string()
    } else {
        format!("is in {dim}")
    };
    let label = target.label();
    Err(Diagnostic::error(
        "imp::sweep-unit",
        format!(
            "`{flag} '{whole}'`: `{}` {got}, but `{label}` is {want}",
            text.trim()
        ),
    )
    .with_help(match target.unit() {
        Some(u) => format!(
            "give every number its unit, as the script does: `{} {u}`",
            text.trim()
        ),
        None => format!("`{label}` is a plain number: leave the unit out"),
    }))
}

/// `x` to 12 significant digits.
fn round12(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// The values of `--grid NAME=REST`.
fn grid_values(whole: &str, rest: &str, target: &Target) -> Result<Vec<f64>, Diagnostic> {
    let f = "--grid";
    let values = if let Some((range, step)) = rest.split_once("..") {
        let (hi, step) = step
            .split_once(" step ")
            .ok_or_else(|| bad(f, whole, "a range needs ` step S`", GRID_HELP))?;
        let lo = in_unit(f, whole, range, target)?;
        let hi = in_unit(f, whole, hi, target)?;
        let step = in_unit(f, whole, step, target)?;
        if step <= 0.0 {
            return Err(bad(f, whole, "the step must be above zero", GRID_HELP));
        }
        let n = ((hi - lo) / step + 1e-9).floor();
        if !(0.0..=MAX_CELLS as f64).contains(&n) {
            return Err(Diagnostic::error(
                "imp::sweep-empty-grid",
                format!("`--grid '{whole}'` has no value: its high end is below its low end"),
            )
            .with_help("write the range from low to high: `NAME=LOW..HIGH step S`"));
        }
        // Rounded to 12 digits, so that `0.1 + 0.05` is the `0.15` the user wrote.
        (0..=n as usize)
            .map(|k| round12(lo + k as f64 * step))
            .collect()
    } else {
        let items: Vec<&str> = rest.split(',').filter(|s| !s.trim().is_empty()).collect();
        if items.is_empty() {
            return Err(Diagnostic::error(
                "imp::sweep-empty-grid",
                format!("`--grid '{whole}'` has no value"),
            )
            .with_help(GRID_HELP));
        }
        items
            .iter()
            .map(|s| in_unit(f, whole, s, target))
            .collect::<Result<Vec<_>, _>>()?
    };
    if let Some(v) = values.iter().find(|v| !target.within(**v)) {
        return Err(out_of_bounds(whole, *v, target));
    }
    Ok(values)
}

fn out_of_bounds(whole: &str, v: f64, target: &Target) -> Diagnostic {
    let [lo, hi] = target.bounds.unwrap_or([f64::NAN; 2]);
    let u = target.unit().map_or(String::new(), |u| format!(" {u}"));
    Diagnostic::error(
        "imp::param-out-of-bounds",
        format!(
            "`--grid '{whole}'` holds {v}{u}, outside `{}`'s bounds [{lo}, {hi}]{u}",
            target.label()
        ),
    )
    .with_help("keep the grid within the param's `in [LOW, HIGH]`")
}

/// `uniform(a, b)` or `normal(mu, sigma)`.
fn distribution(whole: &str, text: &str, target: &Target) -> Result<Dist, Diagnostic> {
    let f = "--vary";
    let (kind, args) = text
        .strip_suffix(')')
        .and_then(|t| t.split_once('('))
        .ok_or_else(|| bad(f, whole, "the distribution is not `KIND(A, B)`", VARY_HELP))?;
    let args: Vec<&str> = args.split(',').collect();
    let [a, b] = args[..] else {
        return Err(bad(f, whole, "a distribution takes two numbers", VARY_HELP));
    };
    let (a, b) = (in_unit(f, whole, a, target)?, in_unit(f, whole, b, target)?);
    match kind.trim() {
        "uniform" if a < b => {
            if let Some([lo, hi]) = target.bounds
                && (b < lo || a > hi)
            {
                return Err(out_of_bounds(whole, a, target));
            }
            Ok(Dist::Uniform(a, b))
        }
        "uniform" => Err(bad(
            f,
            whole,
            "uniform(LOW, HIGH) needs LOW below HIGH",
            VARY_HELP,
        )),
        "normal" if b > 0.0 => Ok(Dist::Normal(a, b)),
        "normal" => Err(bad(
            f,
            whole,
            "normal(MEAN, SIGMA) needs SIGMA above zero",
            VARY_HELP,
        )),
        other => Err(bad(
            f,
            whole,
            format!("`{}` is no distribution imp knows", other.trim()),
            VARY_HELP,
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_read_in_si() {
        assert_eq!(quantity("400 N/m").unwrap(), (400.0, Dim::LIN_STIFFNESS));
        let (v, d) = quantity(" -4 mm").unwrap();
        assert!((v + 0.004).abs() < 1e-15 && d == Dim::LENGTH);
        assert_eq!(quantity("0.5").unwrap(), (0.5, Dim::NONE));
        assert_eq!(quantity("1e-3m").unwrap(), (1e-3, Dim::LENGTH));
        assert!(quantity("abc").is_err());
        assert!(quantity("3 furlong").is_err());
    }
}
