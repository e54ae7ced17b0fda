//! A sweep's report from its runs.csv rows: the success rate with its Wilson 95% interval,
//! overall and per grid cell, the failure messages counted, the phase that failed most, the
//! share of redrawn draws; as `summary.json` and as a printed table.

use super::Sweep;
use super::row::Row;
use serde_json::{Value, json};
use std::collections::BTreeMap;

/// z for a two-sided 95% interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at `z` (`[0, 1]` for no trial).
pub fn wilson(k: usize, n: usize, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Successes among `rows`, as `{runs, succeeded, rate, wilson95}`.
pub fn rate(rows: &[&Row]) -> Value {
    let n = rows.len();
    let k = rows
        .iter()
        .filter(|r| r.get("outcome") == "succeeded")
        .count();
    json!({
        "runs": n,
        "succeeded": k,
        "rate": if n > 0 { k as f64 / n as f64 } else { 0.0 },
        "wilson95": wilson(k, n, Z95),
    })
}

/// `(text, count)` of `key(row)` over the rows that did not succeed, most frequent first.
fn counted(rows: &[Row], key: impl Fn(&Row) -> String) -> Vec<(String, usize)> {
    let mut m: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.get("outcome") != "succeeded") {
        *m.entry(key(r)).or_default() += 1;
    }
    let mut v: Vec<(String, usize)> = m.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v
}

/// The summary of a sweep's `rows`.
pub fn summary(sweep: &Sweep, rows: &[Row]) -> Value {
    let all: Vec<&Row> = rows.iter().collect();
    let plan = &sweep.plan;
    let cells: Vec<Value> = (0..plan.spec.cells())
        .map(|c| {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| r.get("cell") == c.to_string())
                .collect();
            let params: serde_json::Map<String, Value> = plan
                .spec
                .grid
                .iter()
                .zip(plan.cell_values(c))
                .map(|(a, v)| (a.target.label(), json!(v)))
                .collect();
            let mut v = rate(&mine);
            v["cell"] = json!(c);
            v["params"] = Value::Object(params);
            v
        })
        .collect();
    let outcomes = counted(rows, |r| r.get("outcome").to_string());
    let failures = counted(rows, |r| {
        format!("{}: {}", r.get("outcome"), r.get("message"))
    });
    let phases = counted(rows, |r| r.get("failed_phase").to_string());
    let draws: usize = (0..plan.len())
        .filter_map(|i| plan.run(i).ok())
        .map(|r| r.draws as usize)
        .sum();
    let redraws: usize = rows
        .iter()
        .filter_map(|r| r.get("redraws").parse::<usize>().ok())
        .sum();
    let params: Vec<Value> = plan
        .spec
        .targets()
        .iter()
        .map(|t| json!({"name": t.label(), "unit": t.unit(), "bounds": t.bounds}))
        .collect();
    json!({
        "script": sweep.script.display().to_string(),
        "seed": plan.seed,
        "runs_per_cell": plan.runs,
        "planned": plan.len(),
        "done": rows.len(),
        "params": params,
        "overall": rate(&all),
        "cells": cells,
        "outcomes": outcomes.iter().map(|(o, n)| json!({"outcome": o, "count": n})).collect::<Vec<_>>(),
        "failures": failures.iter().map(|(m, n)| json!({"message": m, "count": n})).collect::<Vec<_>>(),
        "failed_most_in": phases.first().map(|(p, n)| json!({"phase": p, "count": n})),
        "redraw_share": if draws > 0 { redraws as f64 / draws as f64 } else { 0.0 },
    })
}

/// The numbers of column `column` over `rows`, or, for a probe name, each row's largest `max`
/// of that probe over the phases. `None` when the name is neither a column nor a probe.
pub fn values(header: &[String], rows: &[Row], column: &str) -> Option<Vec<f64>> {
    let cols: Vec<&String> = if header.iter().any(|h| h == column) {
        header.iter().filter(|h| *h == column).collect()
    } else {
        let prefix = format!("{column}.");
        header
            .iter()
            .filter(|h| {
                h.starts_with(&prefix) && h.ends_with(".max") && h.matches('.').count() == 2
            })
            .collect()
    };
    if cols.is_empty() {
        return None;
    }
    let v = rows
        .iter()
        .map(|r| {
            cols.iter()
                .filter_map(|c| r.get(c).parse::<f64>().ok())
                .fold(f64::NAN, f64::max)
        })
        .collect();
    Some(v)
}

/// The indices of the `k` worst rows: the ones that did not succeed first, then by `rank`'s
/// value (`values`), largest first.
pub fn worst(rows: &[Row], rank: Option<&[f64]>, k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    let key = |i: usize| {
        rank.and_then(|r| r.get(i).copied())
            .filter(|v| v.is_finite())
    };
    order.sort_by(|&a, &b| {
        let ok = |i: usize| rows[i].get("outcome") == "succeeded";
        ok(a).cmp(&ok(b)).then_with(|| match (key(a), key(b)) {
            (Some(x), Some(y)) => y.total_cmp(&x),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        })
    });
    order.truncate(k);
    order.into_iter().filter_map(|i| rows[i].index()).collect()
}

/// The summary as a table for the terminal.
pub fn table(summary: &Value) -> String {
    let pct = |v: &Value| {
        let w = &v["wilson95"];
        format!(
            "{:>3}/{:<3} {:>5.1}%  [{:>5.1}%, {:>5.1}%]",
            v["succeeded"],
            v["runs"],
            100.0 * v["rate"].as_f64().unwrap_or(0.0),
            100.0 * w[0].as_f64().unwrap_or(0.0),
            100.0 * w[1].as_f64().unwrap_or(1.0)
        )
    };
    let mut out = String::new();
    let cells = summary["cells"].as_array().cloned().unwrap_or_default();
    if cells.len() > 1 {
        for c in &cells {
            let ps: Vec<String> = c["params"]
                .as_object()
                .map(|m| m.iter().map(|(k, v)| format!("{k}={v}")).collect())
                .unwrap_or_default();
            out.push_str(&format!("  {:<40} {}\n", ps.join(" "), pct(c)));
        }
    }
    out.push_str(&format!(
        "  {:<40} {}\n",
        "all runs",
        pct(&summary["overall"])
    ));
    for f in summary["failures"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            "  {:>5} x {}\n",
            f["count"],
            f["message"].as_str().unwrap_or("")
        ));
    }
    if let Some(p) = summary["failed_most_in"]["phase"].as_str() {
        out.push_str(&format!("  failed most in phase `{p}`\n"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(i: usize, outcome: &str, f: f64) -> Row {
        let mut r = Row::default();
        for (k, v) in [
            ("index", i.to_string()),
            ("outcome", outcome.into()),
            ("f.a.max", f.to_string()),
            ("f.b.max", (f - 1.0).to_string()),
        ] {
            r.fields.insert(k.into(), v);
        }
        r
    }

    #[test]
    fn the_worst_are_failures_first_then_the_largest() {
        let header: Vec<String> = ["index", "outcome", "f.a.max", "f.b.max"]
            .map(String::from)
            .to_vec();
        let rows = vec![
            row(0, "succeeded", 5.0),
            row(1, "failed", 1.0),
            row(2, "succeeded", 9.0),
            row(3, "failed", 2.0),
        ];
        let v = values(&header, &rows, "f").unwrap();
        assert_eq!(v, [5.0, 1.0, 9.0, 2.0]);
        assert_eq!(
            values(&header, &rows, "f.b.max").unwrap(),
            [4.0, 0.0, 8.0, 1.0]
        );
        assert!(values(&header, &rows, "g").is_none());
        assert_eq!(worst(&rows, Some(&v), 3), [3, 1, 2]);
        assert_eq!(worst(&rows, None, 2), [1, 3]);
    }

    #[test]
    fn wilson_matches_a_hand_computation() {
        // 8 of 10: p = 0.8, z^2 = 3.8415; centre = (0.8 + 0.19207) / 1.38415 = 0.71674,
        // half = 1.95996 / 1.38415 * sqrt(0.016 + 0.0096037) = 0.22658.
        let [lo, hi] = wilson(8, 10, Z95);
        assert!((lo - 0.4902).abs() < 1e-4, "{lo}");
        assert!((hi - 0.9433).abs() < 1e-4, "{hi}");
        assert_eq!(wilson(0, 0, Z95), [0.0, 1.0]);
        let [lo, hi] = wilson(0, 5, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.4345).abs() < 1e-4, "{hi}");
    }
}
