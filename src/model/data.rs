//! `Data`: every buffer the per-tick computations write, allocated once for a model.

use super::Model;
use super::spatial::{Force, Motion, WorldInertia};
use nalgebra::{DMatrix, DVector, IsometryMatrix3};

/// Per-tick state of a [`Model`]: placements, motion subspaces, mass matrix and torques.
/// Create once with [`Data::new`]; the `calc_*` functions then fill it without allocating.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of every body frame in the root frame (index 0 is the root), after
    /// [`super::calc_forward_kinematics`].
    pub body_placements: Vec<IsometryMatrix3<f64>>,
    /// Placement of every frame in the root frame, same order as [`Model::frames`].
    pub frame_placements: Vec<IsometryMatrix3<f64>>,
    /// Joint-space mass matrix (num_dofs × num_dofs), after [`super::calc_mass_matrix`].
    pub mass_matrix: DMatrix<f64>,
    /// Generalized torques from the last [`super::calc_rnea`], [`super::calc_gravity`] or
    /// [`super::calc_coriolis`].
    pub tau: DVector<f64>,
    /// Position of every movable joint (including mimic joints), indexed by body - 1.
    pub(crate) joint_q: Vec<f64>,
    pub(crate) joint_v: Vec<f64>,
    pub(crate) joint_a: Vec<f64>,
    /// Motion subspace of every joint in world axes at the world origin, indexed by body.
    pub(crate) subspaces: Vec<Motion>,
    /// World-frame inertia of each body (own, not composite).
    pub(crate) world_inertias: Vec<WorldInertia>,
    /// Composite inertias for CRBA.
    pub(crate) composite: Vec<WorldInertia>,
    pub(crate) velocities: Vec<Motion>,
    pub(crate) accelerations: Vec<Motion>,
    pub(crate) forces: Vec<Force>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nb = model.num_bodies();
        let nd = model.num_dofs();
        let nj = model.joints.len();
        Data {
            body_placements: vec![IsometryMatrix3::identity(); nb],
            frame_placements: vec![IsometryMatrix3::identity(); model.frames.len()],
            mass_matrix: DMatrix::zeros(nd, nd),
            tau: DVector::zeros(nd),
            joint_q: vec![0.0; nj],
            joint_v: vec![0.0; nj],
            joint_a: vec![0.0; nj],
            subspaces: vec![Motion::zero(); nb],
            world_inertias: vec![WorldInertia::zero(); nb],
            composite: vec![WorldInertia::zero(); nb],
            velocities: vec![Motion::zero(); nb],
            accelerations: vec![Motion::zero(); nb],
            forces: vec![Force::zero(); nb],
        }
    }

    /// Placement of frame `f` in the root frame after forward kinematics.
    pub fn frame_placement(&self, f: super::FrameId) -> &IsometryMatrix3<f64> {
        &self.frame_placements[f.0]
    }
}
