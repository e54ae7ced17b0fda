//! SVG plots of a run trace with phases shaded: references against positions, probes, torques and Jacobian condition numbers.

use super::summary::PhaseSpan;
use super::trace::Trace;
use plotters::prelude::*;
use std::path::Path;

/// One figure: a title, a y-axis label and the trace columns drawn in it.
pub struct Figure<'a> {
    pub title: &'a str,
    pub y_label: &'a str,
    pub columns: Vec<String>,
    /// Log scale for the y axis (condition numbers).
    pub log_y: bool,
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Draws `fig` from `trace` into an SVG at `path`, shading alternate phases.
pub fn draw(path: &Path, trace: &Trace, phases: &[PhaseSpan], fig: &Figure) -> Result<(), String> {
    let series: Vec<(&str, &[f64])> = fig
        .columns
        .iter()
        .filter_map(|c| trace.column(c).map(|v| (c.as_str(), v)))
        .collect();
    if series.is_empty() || trace.t.is_empty() {
        return Err(format!("no data for plot `{}`", fig.title));
    }
    let t0 = trace.t[0];
    let t1 = trace.t[trace.t.len() - 1].max(t0 + 1e-9);
    let finite = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite() && (!fig.log_y || *v > 0.0));
    let (mut lo, mut hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = if fig.log_y { (1.0, 10.0) } else { (-1.0, 1.0) };
    }
    if hi - lo < 1e-12 {
        lo -= 0.5_f64.max(lo.abs() * 0.1);
        hi += 0.5_f64.max(hi.abs() * 0.1);
    }
    let pad = if fig.log_y { 0.0 } else { 0.05 * (hi - lo) };
    let root = SVGBackend::new(path, (1000, 420)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("plot `{}`: {e}", fig.title);
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(fig.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70);
    if fig.log_y {
        let (lo, hi) = (lo.max(1e-12), hi * 1.5);
        let mut chart = builder
            .build_cartesian_2d(t0..t1, (lo..hi).log_scale())
            .map_err(|e| err(&e))?;
        fill(&mut chart, fig, trace, phases, &series, lo, hi, |v| v > 0.0).map_err(|e| err(&e))?;
    } else {
        let (lo, hi) = (lo - pad, hi + pad);
        let mut chart = builder
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| err(&e))?;
        fill(&mut chart, fig, trace, phases, &series, lo, hi, |_| true).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

type Chart<'a, 'b, Y> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>;

/// Mesh, phase shading, the series and the legend: the same on a linear or a log y axis.
#[allow(clippy::too_many_arguments)]
fn fill<'a, 'b: 'a, Y>(
    chart: &mut Chart<'a, 'b, Y>,
    fig: &Figure,
    trace: &Trace,
    phases: &[PhaseSpan],
    series: &[(&str, &[f64])],
    lo: f64,
    hi: f64,
    keep: impl Fn(f64) -> bool,
) -> Result<(), String>
where
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(fig.y_label)
        .draw()
        .map_err(|e| e.to_string())?;
    shade(chart, phases, lo, hi)?;
    lines(chart, trace, series, keep)?;
    legend(chart)
}

fn shade<Y>(
    chart: &mut Chart<'_, '_, Y>,
    phases: &[PhaseSpan],
    lo: f64,
    hi: f64,
) -> Result<(), String>
where
    Y: Ranged<ValueType = f64>,
{
    for (i, p) in phases.iter().enumerate() {
        let colour = if i % 2 == 0 {
            RGBColor(235, 240, 250)
        } else {
            RGBColor(250, 245, 230)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(p.start_s, lo), (p.end_s, hi)],
                colour.filled(),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                p.name.clone(),
                (p.start_s, hi),
                ("sans-serif", 12).into_font().color(&BLACK.mix(0.6)),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn lines<'a, 'b, Y>(
    chart: &mut Chart<'a, 'b, Y>,
    trace: &Trace,
    series: &[(&str, &[f64])],
    keep: impl Fn(f64) -> bool,
) -> Result<(), String>
where
    Y: Ranged<ValueType = f64>,
{
    for (i, (name, vals)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let pts = trace
            .t
            .iter()
            .zip(vals.iter())
            .filter(|(_, v)| v.is_finite() && keep(**v))
            .map(|(t, v)| (*t, *v));
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(name.to_string())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
    }
    Ok(())
}

fn legend<'a, 'b: 'a, Y>(chart: &mut Chart<'a, 'b, Y>) -> Result<(), String>
where
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_an_svg_with_every_series_and_phase() {
        let trace = Trace {
            columns: vec!["a".into(), "b".into()],
            t: (0..100).map(|i| i as f64 * 0.01).collect(),
            phase: vec!["p".into(); 100],
            branches: Vec::new(),
            values: vec![
                (0..100).map(|i| (i as f64 * 0.1).sin()).collect(),
                vec![2.0; 100],
            ],
        };
        let phases = vec![
            PhaseSpan {
                end_s: 0.5,
                ..PhaseSpan::new("first".into(), 0.0)
            },
            PhaseSpan {
                end_s: 0.99,
                ..PhaseSpan::new("second".into(), 0.5)
            },
        ];
        let dir = std::env::temp_dir().join(format!("imp-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let fig = Figure {
            title: "test",
            y_label: "v",
            columns: vec!["a".into(), "b".into(), "missing".into()],
            log_y: false,
        };
        draw(&path, &trace, &phases, &fig).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("first") && svg.contains("second"));
        // Each drawn series has its own colour; a third (the missing column) is not drawn.
        assert!(svg.contains("#1F77B4"), "first series missing");
        assert!(svg.contains("#FF7F0E"), "second series missing");
        assert!(
            !svg.contains("#2CA02C"),
            "a missing column must not be drawn"
        );
        let fig = Figure {
            title: "none",
            y_label: "v",
            columns: vec!["missing".into()],
            log_y: true,
        };
        assert!(draw(&path, &trace, &phases, &fig).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
