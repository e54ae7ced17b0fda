//! Criterion benches of one control tick on Baxter: (a) FK + frame Jacobian + mass matrix for one 7-DOF arm, (b) the full shoeshine composition on both arms (FK, chain Jacobians, Cartesian, joint and two-hand elements, saturation).

#[path = "../tests/control_support/mod.rs"]
mod control_support;

use criterion::{Criterion, criterion_group, criterion_main};
use imp::model::{ReferenceFrame, calc_chain_jacobian, calc_forward_kinematics, calc_mass_matrix};
use nalgebra::DMatrix;
use std::hint::black_box;

fn bench_arm_model(c: &mut Criterion) {
    let s = control_support::shoeshine();
    let model = s.model;
    let mut data = s.mdata;
    let arm = model.chain("base", "left_gripper").expect("left arm");
    let mut q = s.cdata.q.clone();
    let mut j = DMatrix::zeros(6, arm.num_dofs());
    let mut k = 0usize;
    c.bench_function("a_arm_fk_jacobian_mass_matrix", |b| {
        b.iter(|| {
            k = (k + 1) % 64;
            q[arm.dofs()[0]] = -0.0842 + 1e-3 * k as f64;
            calc_forward_kinematics(&model, &mut data, black_box(q.as_slice()));
            calc_chain_jacobian(
                &model,
                &data,
                &arm,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            );
            black_box(calc_mass_matrix(&model, &mut data));
            black_box(&j);
        })
    });
}

fn bench_shoeshine_tick(c: &mut Criterion) {
    let mut s = control_support::shoeshine();
    s.tick();
    let mut k = 0usize;
    c.bench_function("b_shoeshine_tick", |b| {
        b.iter(|| {
            k = (k + 1) % 64;
            // Vary the state so nothing is cached between iterations.
            s.cdata.q[1] += if k < 32 { 1e-5 } else { -1e-5 };
            s.cdata.qdot[2] = 1e-3 * k as f64;
            black_box(s.tick());
            black_box(&s.cdata.tau);
        })
    });
}

criterion_group!(benches, bench_arm_model, bench_shoeshine_tick);
criterion_main!(benches);
