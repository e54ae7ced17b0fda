//! Chains: the joints between a base frame and a tip frame, so that controllers can work per arm.

use super::{BodyId, FrameId, Model};
use crate::diagnostics::Diagnostic;
use nalgebra::{DMatrix, DVector};

/// One joint on a chain: its body, the chain column it drives and the mimic multiplier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainColumn {
    pub body: BodyId,
    /// Column in the chain Jacobian (index into [`Chain::dofs`]).
    pub column: usize,
    pub scale: f64,
}

/// The joints from a base frame down to a tip frame, in chain order (base side first).
/// `dofs()[k]` is the index into `q`, `v` and torques of chain coordinate `k`.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    base: FrameId,
    tip: FrameId,
    columns: Vec<ChainColumn>,
    dofs: Vec<usize>,
}

impl Chain {
    pub(crate) fn new(model: &Model, base: &str, tip: &str) -> Result<Chain, Diagnostic> {
        let base_id = model.find_frame(base)?;
        let tip_id = model.find_frame(tip)?;
        let base_body = model.frames[base_id.0].body;
        let tip_body = model.frames[tip_id.0].body;
        let bs = model.support(base_body);
        let ts = model.support(tip_body);
        if bs.len() > ts.len() || ts[..bs.len()] != *bs {
            return Err(Diagnostic::error(
                "imp::chain-not-ancestor",
                format!("frame `{base}` is not on the path from the robot's root to `{tip}`"),
            )
            .with_help(format!(
                "pick a base that `{tip}` hangs from, such as the root link `{}`",
                model.frames[0].name
            )));
        }
        let mut dofs: Vec<usize> = Vec::new();
        let mut columns = Vec::new();
        for &b in &ts[bs.len()..] {
            let j = &model.joints[b.0 - 1];
            let column = match dofs.iter().position(|&d| d == j.dof) {
                Some(c) => c,
                None => {
                    dofs.push(j.dof);
                    dofs.len() - 1
                }
            };
            columns.push(ChainColumn {
                body: b,
                column,
                scale: j.mimic.map_or(1.0, |m| m.multiplier),
            });
        }
        Ok(Chain {
            base: base_id,
            tip: tip_id,
            columns,
            dofs,
        })
    }

    pub fn base(&self) -> FrameId {
        self.base
    }

    pub fn tip(&self) -> FrameId {
        self.tip
    }

    /// Number of independent coordinates on the chain.
    pub fn num_dofs(&self) -> usize {
        self.dofs.len()
    }

    /// Indices into `q`/`v`/torques of the chain's coordinates, base side first.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// The joints on the chain (mimic joints included) with the column each drives.
    pub fn columns(&self) -> &[ChainColumn] {
        &self.columns
    }

    /// Names of the chain's coordinates.
    pub fn dof_names<'m>(&self, model: &'m Model) -> Vec<&'m str> {
        self.dofs
            .iter()
            .map(|&d| model.dof_names[d].as_str())
            .collect()
    }

    /// Copies the chain's entries of a full vector (`full[dofs[k]]`) into `out[k]`.
    pub fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (o, &d) in out.iter_mut().zip(&self.dofs) {
            *o = full[d];
        }
    }

    /// Adds chain-space values `part[k]` into `full[dofs[k]]` (e.g. chain torques into robot torques).
    pub fn scatter_add(&self, part: &[f64], full: &mut [f64]) {
        for (p, &d) in part.iter().zip(&self.dofs) {
            full[d] += p;
        }
    }

    /// The chain's block of a full num_dofs × num_dofs matrix (e.g. the mass matrix).
    /// `out` is resized only if its shape is wrong.
    pub fn gather_matrix(&self, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let n = self.num_dofs();
        if out.shape() != (n, n) {
            *out = DMatrix::zeros(n, n);
        }
        for (r, &dr) in self.dofs.iter().enumerate() {
            for (c, &dc) in self.dofs.iter().enumerate() {
                out[(r, c)] = full[(dr, dc)];
            }
        }
    }

    /// The chain's entries of a full vector as a new vector (allocates; not for the tick loop).
    pub fn gathered(&self, full: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(self.num_dofs(), self.dofs.iter().map(|&d| full[d]))
    }
}
