//! Joint-space dynamics over the tree: the mass matrix by the composite rigid body algorithm and
//! inverse dynamics (gravity, Coriolis) by the recursive Newton–Euler algorithm, both in world axes.

use super::spatial::{Force, Motion, WorldInertia};
use super::{Data, Model};
use nalgebra::{DMatrix, DVector};

fn update_world_inertias(model: &Model, data: &mut Data) {
    for b in 1..model.num_bodies() {
        let w = WorldInertia::from_local(&model.inertias[b], &data.body_placements[b]);
        data.world_inertias[b] = w;
        data.composite[b] = w;
    }
    for b in (2..model.num_bodies()).rev() {
        let p = model.joints[b - 1].parent.0;
        if p > 0 {
            let c = data.composite[b];
            data.composite[p].add_assign(&c);
        }
    }
}

#[inline]
fn scale_of(model: &Model, b: usize) -> f64 {
    model.joints[b - 1].mimic.map_or(1.0, |m| m.multiplier)
}

/// Computes the joint-space mass matrix M(q) into `data.mass_matrix` (symmetric, full) at the
/// configuration of the last [`super::calc_forward_kinematics`]. Allocates nothing.
pub fn calc_mass_matrix<'d>(model: &Model, data: &'d mut Data) -> &'d DMatrix<f64> {
    update_world_inertias(model, data);
    data.mass_matrix.fill(0.0);
    for b in 1..model.num_bodies() {
        let f = data.composite[b].apply(&data.subspaces[b]);
        let db = model.joints[b - 1].dof;
        let sb = scale_of(model, b);
        for a in model.support(super::BodyId(b)) {
            let a = a.0;
            let da = model.joints[a - 1].dof;
            let val = data.subspaces[a].dot(&f) * sb * scale_of(model, a);
            if a == b {
                data.mass_matrix[(db, db)] += val;
            } else {
                data.mass_matrix[(da, db)] += val;
                data.mass_matrix[(db, da)] += val;
            }
        }
    }
    &data.mass_matrix
}

/// Gravity torques g(q) (the torques that hold the robot still) into `data.tau`, at the
/// configuration of the last [`super::calc_forward_kinematics`]. Allocates nothing.
pub fn calc_gravity<'d>(model: &Model, data: &'d mut Data) -> &'d DVector<f64> {
    update_world_inertias(model, data);
    data.tau.fill(0.0);
    let a0 = Motion {
        lin: -model.gravity,
        ang: nalgebra::Vector3::zeros(),
    };
    for b in 1..model.num_bodies() {
        let f = data.composite[b].apply(&a0);
        let d = model.joints[b - 1].dof;
        data.tau[d] += scale_of(model, b) * data.subspaces[b].dot(&f);
    }
    &data.tau
}

fn rnea_impl(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>, gravity: bool) {
    assert_eq!(v.len(), model.num_dofs(), "v has the wrong length");
    if let Some(a) = a {
        assert_eq!(a.len(), model.num_dofs(), "a has the wrong length");
    }
    update_world_inertias(model, data);
    data.velocities[0] = Motion::zero();
    data.accelerations[0] = Motion {
        lin: if gravity {
            -model.gravity
        } else {
            nalgebra::Vector3::zeros()
        },
        ang: nalgebra::Vector3::zeros(),
    };
    for b in 1..model.num_bodies() {
        let j = &model.joints[b - 1];
        let s = scale_of(model, b);
        let vb = s * v[j.dof];
        let ab = a.map_or(0.0, |a| s * a[j.dof]);
        data.joint_v[b - 1] = vb;
        data.joint_a[b - 1] = ab;
        let sm = data.subspaces[b];
        let p = j.parent.0;
        let vj = sm.scaled(vb);
        let vel = data.velocities[p].add(&vj);
        let acc = data.accelerations[p]
            .add(&sm.scaled(ab))
            .add(&vel.cross_motion(&vj));
        let y = &data.world_inertias[b];
        let mut f = y.apply(&acc);
        f.add_assign(&vel.cross_force(&y.apply(&vel)));
        data.velocities[b] = vel;
        data.accelerations[b] = acc;
        data.forces[b] = f;
    }
    data.tau.fill(0.0);
    for b in (1..model.num_bodies()).rev() {
        let j = &model.joints[b - 1];
        let f = data.forces[b];
        data.tau[j.dof] += scale_of(model, b) * data.subspaces[b].dot(&f);
        let p = j.parent.0;
        if p > 0 {
            data.forces[p].add_assign(&f);
        }
    }
    data.forces[0] = Force::zero();
}

/// Inverse dynamics τ = M(q) a + C(q, v) v + g(q) into `data.tau`, at the configuration of the
/// last [`super::calc_forward_kinematics`]. Joint damping is not included. Allocates nothing.
pub fn calc_rnea<'d>(model: &Model, data: &'d mut Data, v: &[f64], a: &[f64]) -> &'d DVector<f64> {
    rnea_impl(model, data, v, Some(a), true);
    &data.tau
}

/// Coriolis and centrifugal torques C(q, v) v into `data.tau` (no gravity, no acceleration).
pub fn calc_coriolis<'d>(model: &Model, data: &'d mut Data, v: &[f64]) -> &'d DVector<f64> {
    rnea_impl(model, data, v, None, false);
    &data.tau
}
