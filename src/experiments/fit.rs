//! Fits used by system identification: least-squares lines with a 95% interval on the slope,
//! and the step response of k/(m s² + b s + k) fitted for b and m by Levenberg–Marquardt.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{Complex, DVector, Dyn, Owned, U2, Vector2};

/// A straight line y = slope·x + intercept fitted by ordinary least squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// 95% confidence interval of the slope, `[lo, hi]`.
    pub slope_ci95: [f64; 2],
    pub num_points: usize,
}

/// Two-sided 97.5% quantile of Student's t with `dof` degrees of freedom (table for small
/// samples, the normal value beyond).
fn t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::INFINITY,
        d if d <= 30 => TABLE[d - 1],
        d if d <= 60 => 2.000 + (2.042 - 2.000) * (60 - d) as f64 / 30.0,
        d if d <= 120 => 1.980 + (2.000 - 1.980) * (120 - d) as f64 / 60.0,
        _ => 1.960,
    }
}

/// Least-squares line through `(x, y)`; `None` with fewer than three points or no spread in x.
pub fn calc_line_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x[..n]
        .iter()
        .zip(&y[..n])
        .map(|(a, b)| (a - mx) * (b - my))
        .sum();
    if sxx <= 0.0 || !sxx.is_finite() {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = x[..n]
        .iter()
        .zip(&y[..n])
        .map(|(a, b)| (b - slope * a - intercept).powi(2))
        .sum();
    let se = (sse / (n - 2) as f64 / sxx).sqrt();
    let half = t_975(n - 2) * se;
    Some(LineFit {
        slope,
        intercept,
        slope_ci95: [slope - half, slope + half],
        num_points: n,
    })
}

/// Response of k/(m s² + b s + k) at time `t` after a unit step.
pub fn calc_unit_step(k: f64, b: f64, m: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let disc = Complex::new(b * b - 4.0 * m * k, 0.0).sqrt();
    let s1 = (Complex::new(-b, 0.0) + disc) / (2.0 * m);
    let s2 = (Complex::new(-b, 0.0) - disc) / (2.0 * m);
    let gap = s1 - s2;
    if gap.norm() < 1e-9 * (1.0 + s1.norm()) {
        // Critically damped.
        let w = -s1.re;
        return 1.0 - (1.0 + w * t) * (-w * t).exp();
    }
    let y = Complex::new(1.0, 0.0) + (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / gap;
    y.re
}

/// Result of fitting a step response for b and m with k fixed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFit {
    pub b: f64,
    pub m: f64,
    /// Root-mean-square residual, m.
    pub rms: f64,
    pub converged: bool,
}

struct StepProblem<'a> {
    k: f64,
    amplitude: f64,
    t: &'a [f64],
    y: &'a [f64],
    p: Vector2<f64>,
}

impl StepProblem<'_> {
    fn calc_residuals_at(&self, p: &Vector2<f64>) -> DVector<f64> {
        let (b, m) = (p[0], p[1]);
        DVector::from_iterator(
            self.t.len(),
            self.t
                .iter()
                .zip(self.y)
                .map(|(&t, &y)| self.amplitude * calc_unit_step(self.k, b, m, t) - y),
        )
    }
}

impl LeastSquaresProblem<f64, Dyn, U2> for StepProblem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U2>;
    type ParameterStorage = Owned<f64, U2>;

    fn set_params(&mut self, p: &Vector2<f64>) {
        self.p = *p;
    }

    fn params(&self) -> Vector2<f64> {
        self.p
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        if self.p[0] <= 0.0 || self.p[1] <= 0.0 {
            return None;
        }
        let r = self.calc_residuals_at(&self.p);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<nalgebra::OMatrix<f64, Dyn, U2>> {
        let mut j = nalgebra::OMatrix::<f64, Dyn, U2>::zeros(self.t.len());
        for c in 0..2 {
            let h = 1e-6 * self.p[c].abs().max(1e-3);
            let mut hi = self.p;
            let mut lo = self.p;
            hi[c] += h;
            lo[c] -= h;
            if lo[c] <= 0.0 {
                return None;
            }
            let d = (self.calc_residuals_at(&hi) - self.calc_residuals_at(&lo)) / (2.0 * h);
            j.set_column(c, &d);
        }
        Some(j)
    }
}

/// Fits `y(t) ≈ amplitude · step(t)` of k/(m s² + b s + k) for b and m, k fixed, starting from
/// `(b0, m0)`. `t` is time since the step. `None` if the data are empty or the fit diverges.
pub fn calc_step_fit(
    k: f64,
    amplitude: f64,
    t: &[f64],
    y: &[f64],
    b0: f64,
    m0: f64,
) -> Option<StepFit> {
    let n = t.len().min(y.len());
    if n < 3 || !(k > 0.0 && b0 > 0.0 && m0 > 0.0) {
        return None;
    }
    let problem = StepProblem {
        k,
        amplitude,
        t: &t[..n],
        y: &y[..n],
        p: Vector2::new(b0, m0),
    };
    let (done, report) = LevenbergMarquardt::new().minimize(problem);
    let p = done.p;
    let r = done.calc_residuals_at(&p);
    let rms = (r.norm_squared() / n as f64).sqrt();
    if !(p[0] > 0.0 && p[1] > 0.0 && rms.is_finite()) {
        return None;
    }
    Some(StepFit {
        b: p[0],
        m: p[1],
        rms,
        converged: report.termination.was_successful(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_fit_recovers_slope_with_interval() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.001).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| 500.0 * v + 0.3 + if i % 2 == 0 { 0.01 } else { -0.01 })
            .collect();
        let f = calc_line_fit(&x, &y).unwrap();
        assert!((f.slope - 500.0).abs() < 0.5, "{f:?}");
        assert!(f.slope_ci95[0] < f.slope && f.slope < f.slope_ci95[1]);
        assert!(calc_line_fit(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
    }

    #[test]
    fn step_fit_recovers_b_and_m() {
        let (k, b, m) = (500.0, 31.4, 4.4);
        let t: Vec<f64> = (0..1500).map(|i| i as f64 * 0.002).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 0.05 * calc_unit_step(k, b, m, t))
            .collect();
        let f = calc_step_fit(k, 0.05, &t, &y, 20.0, 8.0).unwrap();
        assert!((f.b - b).abs() < 1e-3 && (f.m - m).abs() < 1e-3, "{f:?}");
        // Overdamped data too.
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 0.05 * calc_unit_step(k, 200.0, m, t))
            .collect();
        let f = calc_step_fit(k, 0.05, &t, &y, 50.0, 2.0).unwrap();
        assert!((f.b - 200.0).abs() < 0.1, "{f:?}");
    }
}
