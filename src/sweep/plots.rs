//! SVG plots of a sweep: the success rate against each swept param, with its Wilson 95%
//! interval as error bars (a grid param at each of its values, a varied one in bins).

use super::report::wilson;
use super::row::Row;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const Z95: f64 = 1.959_963_984_540_054;
const BINS: usize = 8;

/// One point: the param's value (a bin's centre), successes and runs.
type Point = (f64, usize, usize);

/// The points of column `param`: one per distinct value when there are at most `BINS`, else
/// `BINS` bins of equal width.
fn points(rows: &[Row], param: &str) -> Vec<Point> {
    let mut vals: Vec<(f64, bool)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                r.get(param).parse::<f64>().ok()?,
                r.get("outcome") == "succeeded",
            ))
        })
        .collect();
    vals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut distinct: Vec<f64> = vals.iter().map(|v| v.0).collect();
    distinct.dedup();
    let key: Box<dyn Fn(f64) -> f64> = if distinct.len() <= BINS {
        Box::new(|x| x)
    } else {
        let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
        let w = (hi - lo) / BINS as f64;
        Box::new(move |x| {
            let b = (((x - lo) / w) as usize).min(BINS - 1);
            lo + (b as f64 + 0.5) * w
        })
    };
    let mut out: Vec<Point> = Vec::new();
    for (x, ok) in vals {
        let k = key(x);
        match out.last_mut() {
            Some(p) if p.0 == k => {
                p.1 += usize::from(ok);
                p.2 += 1;
            }
            _ => out.push((k, usize::from(ok), 1)),
        }
    }
    out
}

/// Draws `success_vs_PARAM.svg` in `dir` for each of `params` (labels, with units), returning
/// the files written.
pub fn draw_all(
    dir: &Path,
    rows: &[Row],
    params: &[(String, Option<String>)],
) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for (label, unit) in params {
        let pts = points(rows, label);
        if pts.is_empty() {
            continue;
        }
        let safe: String = label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let path = dir.join(format!("success_vs_{safe}.svg"));
        let x_label = match unit {
            Some(u) => format!("{label} ({u})"),
            None => label.clone(),
        };
        draw(&path, &pts, &x_label).map_err(|e| format!("plot `{}`: {e}", path.display()))?;
        files.push(path);
    }
    Ok(files)
}

/// Draws a histogram of `values` (20 bins) into `path`; non-finite values are left out.
pub fn histogram(path: &Path, values: &[f64], label: &str) -> Result<(), String> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Err(format!("no number to plot for `{label}`"));
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(*x), h.max(*x))
        });
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    const N: usize = 20;
    let w = (hi - lo) / N as f64;
    let mut counts = [0usize; N];
    for x in &v {
        counts[(((x - lo) / w) as usize).min(N - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
    let err = |e: &dyn std::fmt::Display| format!("plot `{}`: {e}", path.display());
    let root = SVGBackend::new(path, (800, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{label} over {} runs", v.len()), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(label)
        .y_desc("runs")
        .draw()
        .map_err(|e| err(&e))?;
    let blue = RGBColor(31, 119, 180);
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + i as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w, c as f64)], blue.mix(0.7).filled())
        }))
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

fn draw(path: &Path, pts: &[Point], x_label: &str) -> Result<(), Box<dyn std::error::Error>> {
    let (mut lo, mut hi) = (pts[0].0, pts[pts.len() - 1].0);
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5_f64.max(lo.abs() * 0.1)
    };
    (lo, hi) = (lo - pad, hi + pad);
    let root = SVGBackend::new(path, (800, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("success rate against {x_label}"),
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..1.05)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("success rate (Wilson 95%)")
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    // The interval: a vertical bar with caps a fiftieth of the axis wide.
    let cap = (hi - lo) / 100.0;
    for &(x, k, n) in pts {
        let [a, b] = wilson(k, n, Z95);
        let bar = vec![
            vec![(x, a), (x, b)],
            vec![(x - cap, a), (x + cap, a)],
            vec![(x - cap, b), (x + cap, b)],
        ];
        chart.draw_series(
            bar.into_iter()
                .map(|p| PathElement::new(p, blue.stroke_width(1))),
        )?;
    }
    chart.draw_series(
        pts.iter()
            .map(|&(x, k, n)| Circle::new((x, k as f64 / n as f64), 4, blue.filled())),
    )?;
    chart.draw_series(LineSeries::new(
        pts.iter().map(|&(x, k, n)| (x, k as f64 / n as f64)),
        blue.stroke_width(1),
    ))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(x: f64, ok: bool) -> Row {
        let mut r = Row::default();
        r.fields.insert("k".into(), x.to_string());
        r.fields.insert(
            "outcome".into(),
            if ok { "succeeded" } else { "failed" }.into(),
        );
        r
    }

    #[test]
    fn grid_values_are_points_and_draws_are_binned() {
        let rows = vec![row(1.0, true), row(1.0, false), row(2.0, true)];
        assert_eq!(points(&rows, "k"), vec![(1.0, 1, 2), (2.0, 1, 1)]);
        let rows: Vec<Row> = (0..80).map(|i| row(i as f64, i % 2 == 0)).collect();
        let p = points(&rows, "k");
        assert_eq!(p.len(), BINS);
        assert_eq!(p.iter().map(|p| p.2).sum::<usize>(), 80);
        let dir = std::env::temp_dir().join(format!("imp-sweep-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = draw_all(&dir, &rows, &[("k".into(), Some("m".into()))]).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        assert!(svg.contains("<svg") && svg.contains("k (m)"));
        let h = dir.join("h.svg");
        histogram(&h, &[1.0, 2.0, 2.5, f64::NAN], "f").unwrap();
        assert!(
            std::fs::read_to_string(&h)
                .unwrap()
                .contains("f over 3 runs")
        );
        assert!(histogram(&h, &[f64::NAN], "f").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
