//! The runs of a sweep: grid cells × Monte Carlo runs, each run's draws and simulator seed from
//! the sweep seed and the run's index alone (a counter-based generator), so that any run can be
//! made again, by itself, on any machine.

use super::spec::{Dist, Spec, Target};
use crate::diagnostics::Diagnostic;

/// One run: its index, its grid cell, the value of every swept number (the grid's, then the
/// varied ones, in SI) and the simulator's seed.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    pub index: usize,
    pub cell: usize,
    pub values: Vec<f64>,
    pub seed: u64,
    /// Draws thrown away because they fell outside a param's bounds.
    pub redraws: u32,
    /// Draws taken (kept or redrawn).
    pub draws: u32,
}

/// A sweep's runs: `runs` per grid cell.
#[derive(Clone, Debug)]
pub struct Plan {
    pub spec: Spec,
    pub runs: usize,
    pub seed: u64,
}

/// The most draws of one number before a run gives up on its bounds.
const MAX_DRAWS: u32 = 1000;

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The counter-based generator: 64 random bits for (sweep seed, run, stream, counter).
fn bits(seed: u64, index: usize, stream: u64, counter: u64) -> u64 {
    mix(mix(mix(mix(seed) ^ index as u64) ^ stream) ^ counter)
}

/// A uniform number in [0, 1).
fn unit(seed: u64, index: usize, stream: u64, counter: u64) -> f64 {
    (bits(seed, index, stream, counter) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// One draw of `dist`, the `n`-th of number `stream` in run `index`.
fn draw(dist: Dist, seed: u64, index: usize, stream: u64, n: u32) -> f64 {
    let c = 2 * n as u64;
    match dist {
        Dist::Uniform(a, b) => a + (b - a) * unit(seed, index, stream, c),
        Dist::Normal(mu, sigma) => {
            // Box-Muller; 1 - u is in (0, 1], so the logarithm is finite.
            let u1 = 1.0 - unit(seed, index, stream, c);
            let u2 = unit(seed, index, stream, c + 1);
            mu + sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }
}

impl Plan {
    /// How many runs the sweep has.
    pub fn len(&self) -> usize {
        self.spec.cells() * self.runs
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid values of cell `cell` (the last axis changes fastest).
    pub fn cell_values(&self, cell: usize) -> Vec<f64> {
        let mut rest = cell;
        let mut out = vec![0.0; self.spec.grid.len()];
        for (i, axis) in self.spec.grid.iter().enumerate().rev() {
            out[i] = axis.values[rest % axis.values.len()];
            rest /= axis.values.len();
        }
        out
    }

    /// Run `index`: its cell's grid values, its draws and its simulator seed.
    pub fn run(&self, index: usize) -> Result<RunSpec, Diagnostic> {
        let cell = index / self.runs.max(1);
        let mut values = self.cell_values(cell);
        let (mut redraws, mut draws) = (0, 0);
        for (j, v) in self.spec.vary.iter().enumerate() {
            let mut n = 0;
            let x = loop {
                let x = draw(v.dist, self.seed, index, j as u64 + 1, n);
                n += 1;
                if v.target.within(x) {
                    break x;
                }
                if n == MAX_DRAWS {
                    return Err(Diagnostic::error(
                        "imp::sweep-redraw",
                        format!(
                            "run {index}: {MAX_DRAWS} draws of `{}` all fell outside its bounds",
                            v.target.label()
                        ),
                    )
                    .with_help("narrow the distribution to the param's `in [LOW, HIGH]`"));
                }
            };
            redraws += n - 1;
            draws += n;
            values.push(x);
        }
        Ok(RunSpec {
            index,
            cell,
            values,
            seed: bits(self.seed, index, 0, 0),
            redraws,
            draws,
        })
    }

    /// The `--set NAME=VALUE` pairs of `run`, in the script's spelling: one per param, a vector
    /// param's other entries at their defaults.
    pub fn sets(&self, run: &RunSpec) -> Vec<(String, String)> {
        let mut out: Vec<(String, Vec<f64>, &Target)> = Vec::new();
        for (t, v) in self.spec.targets().into_iter().zip(&run.values) {
            let i = match out.iter().position(|(n, _, _)| *n == t.name) {
                Some(i) => i,
                None => {
                    out.push((t.name.clone(), t.default.clone(), t));
                    out.len() - 1
                }
            };
            match t.index {
                Some(k) => out[i].1[k] = *v,
                None => out[i].1 = vec![*v],
            }
        }
        out.into_iter()
            .map(|(name, vals, t)| {
                let nums: Vec<String> = vals.iter().map(|v| format!("{v}")).collect();
                let text = match t.index {
                    Some(_) => format!("[{}]", nums.join(", ")),
                    None => nums.join(""),
                };
                let text = match t.unit() {
                    Some(u) => format!("{text} {u}"),
                    None => text,
                };
                (name, text)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::units::Dim;
    use crate::sweep::spec::{Axis, Vary};

    fn target(name: &str, bounds: Option<[f64; 2]>) -> Target {
        Target {
            name: name.into(),
            index: None,
            dim: Dim::LENGTH,
            bounds,
            default: vec![0.0],
        }
    }

    fn plan() -> Plan {
        Plan {
            spec: Spec {
                grid: vec![Axis {
                    target: target("a", None),
                    values: vec![1.0, 2.0, 3.0],
                }],
                vary: vec![Vary {
                    target: target("b", Some([0.0, 1.0])),
                    dist: Dist::Normal(0.9, 0.5),
                }],
            },
            runs: 4,
            seed: 7,
        }
    }

    #[test]
    fn draws_depend_on_seed_and_index_alone_and_stay_in_bounds() {
        let p = plan();
        assert_eq!(p.len(), 12);
        let all: Vec<RunSpec> = (0..12).map(|i| p.run(i).unwrap()).collect();
        // In any order, the same run is the same.
        assert_eq!(p.run(9).unwrap(), all[9]);
        assert_eq!(all[5].cell, 1);
        assert_eq!(all[5].values[0], 2.0);
        assert!(all.iter().all(|r| (0.0..=1.0).contains(&r.values[1])));
        // A normal around 0.9 with sigma 0.5 leaves [0, 1] often: some draws were redrawn.
        assert!(all.iter().map(|r| r.redraws).sum::<u32>() > 0);
        let other = Plan {
            seed: 8,
            ..p.clone()
        };
        assert_ne!(other.run(9).unwrap().values, all[9].values);
        assert_ne!(all[0].seed, all[1].seed);
        assert_eq!(p.sets(&all[0])[0], ("a".into(), "1 m".into()));
    }
}
