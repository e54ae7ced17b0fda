//! Shared helpers for the Ch. 6 nullspace examples: output folder, planar-arm kinematics from the model's URDFs, CSV writing and SVG line plots.
#![allow(dead_code)]

use imp::model::{
    Chain, Data, Model, ReferenceFrame, calc_chain_jacobian, calc_forward_kinematics,
};
use nalgebra::DMatrix;
use plotters::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The output folder: the first command-line argument, or `target/examples-out/`.
pub fn out_dir() -> Result<PathBuf, String> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/examples-out"))
        });
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    Ok(dir)
}

/// One 16-bit encoder count in degrees.
pub const ENCODER_STEP_DEG: f64 = 360.0 / 65536.0;

/// θ samples from `max_deg` down to 0 at encoder resolution (multiples of one count, 0 last).
pub fn theta_samples(max_deg: f64) -> Vec<f64> {
    let n = (max_deg / ENCODER_STEP_DEG).floor() as usize;
    let mut v: Vec<f64> = (0..=n).rev().map(|k| k as f64 * ENCODER_STEP_DEG).collect();
    if v.first().is_some_and(|t| *t < max_deg) {
        v.insert(0, max_deg);
    }
    v
}

/// A planar arm from the model's test URDFs and its base→tip chain.
pub struct Planar {
    pub model: Model,
    pub data: Data,
    pub chain: Chain,
    pub jacobian: DMatrix<f64>,
}

impl Planar {
    pub fn load(n: usize) -> Result<Self, String> {
        let path = PathBuf::from(format!(
            "{}/tests/models/planar{n}.urdf",
            env!("CARGO_MANIFEST_DIR")
        ));
        let model = Model::from_urdf_file(&path).map_err(|d| d.render(100))?;
        let chain = model.chain("base", "tip").map_err(|d| d.render(100))?;
        let data = Data::new(&model);
        let jacobian = DMatrix::zeros(6, chain.num_dofs());
        Ok(Planar {
            model,
            data,
            chain,
            jacobian,
        })
    }

    /// The 6×n LOCAL_WORLD_ALIGNED tip Jacobian at `q` (radians).
    pub fn calc_jacobian(&mut self, q: &[f64]) -> &DMatrix<f64> {
        calc_forward_kinematics(&self.model, &mut self.data, q);
        calc_chain_jacobian(
            &self.model,
            &self.data,
            &self.chain,
            ReferenceFrame::LocalWorldAligned,
            &mut self.jacobian,
        );
        &self.jacobian
    }
}

/// Rows of a 6×n Jacobian (e.g. x, y, rz = 0, 1, 5).
pub fn task_rows(j: &DMatrix<f64>, rows: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), j.ncols(), |r, c| j[(rows[r], c)])
}

/// Writes a CSV with a header line.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), String> {
    let mut f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut text = header.join(",");
    text.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| format!("{x:.17e}")).collect();
        text.push_str(&line.join(","));
        text.push('\n');
    }
    f.write_all(text.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// One named line.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

/// An SVG line plot; `log_y` plots on a log scale (non-positive values are dropped).
pub fn plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let pts = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .cloned()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!log_y || *y > 0.0))
            .collect()
    };
    let all: Vec<(f64, f64)> = series.iter().flat_map(pts).collect();
    if all.is_empty() {
        return Err(format!("{}: nothing to plot", path.display()));
    }
    let (mut x0, mut x1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (mut y0, mut y1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if x1 <= x0 {
        x1 = x0 + 1.0;
        x0 -= 1.0;
    }
    if log_y {
        y0 /= 2.0;
        y1 *= 2.0;
    } else {
        let pad = 0.05 * (y1 - y0).max(1e-12);
        y0 -= pad;
        y1 += pad;
    }
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .draw()
                .map_err(|e| err(&e))?;
            for (i, s) in series.iter().enumerate() {
                let c = COLOURS[i % COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(pts(s), c.stroke_width(2)))
                    .map_err(|e| err(&e))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }};
    }
    if log_y {
        draw!(
            builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| err(&e))?
        );
    } else {
        draw!(
            builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| err(&e))?
        );
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
