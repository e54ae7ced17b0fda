//! Criterion bench (a) of issue 3: forward kinematics + frame Jacobian + mass matrix for one
//! 7-DOF Baxter arm (the other joints locked, as Pinocchio's reduced model), and the same on the
//! full 15-DOF Baxter tree. Compare with `tests/peers/pinocchio_bench.py`. Like Pinocchio's
//! `computeJointJacobians` + `updateFramePlacement` + `crba`, only joint placements and the one
//! frame are computed (`calc_joint_kinematics`), not all ~70 link frames.
//!
//! Rerun: `cargo bench --bench model`, then for Pinocchio on the same arm in the same session
//! `.venv/bin/python tests/peers/pinocchio_bench.py BAXTER_URDF --cpp`
//! on the same file (the thesis's Baxter where `package://baxter_description` resolves, else
//! hpp-baxter; see `tests/support/robots.rs`).
//! (Python-binding times in µs, C++ times in ns).

#[path = "../tests/support/robots.rs"]
mod robots;

use criterion::{Criterion, criterion_group, criterion_main};
use imp::model::{
    Data, LoadOptions, Model, ReferenceFrame, calc_chain_jacobian, calc_frame_jacobian,
    calc_joint_kinematics, calc_mass_matrix,
};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::path::PathBuf;

const ARM: [&str; 7] = [
    "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2",
];
const Q: [f64; 7] = [-0.0820, 0.2963, -1.3254, 1.7641, 0.4177, -1.1360, -1.7603];

fn baxter() -> PathBuf {
    robots::baxter_urdf()
}

fn bench(c: &mut Criterion) {
    let path = baxter();
    let full = Model::from_urdf_file(&path).unwrap();
    let locked = full
        .dof_names()
        .iter()
        .filter(|n| !ARM.contains(&n.as_str()))
        .map(|n| (n.clone(), 0.0))
        .collect();
    let arm = Model::from_urdf_file_with(
        &path,
        &LoadOptions {
            locked,
            gravity: None,
        },
    )
    .unwrap();
    assert_eq!(arm.num_dofs(), 7);

    let hand = robots::baxter_hand(&path, "left");
    let tip = arm.find_frame(&hand).unwrap();
    let mut data = Data::new(&arm);
    let mut j = DMatrix::zeros(6, 7);
    c.bench_function("baxter_arm_fk_jacobian_crba", |b| {
        b.iter(|| {
            calc_joint_kinematics(&arm, &mut data, black_box(&Q));
            calc_frame_jacobian(&arm, &data, tip, ReferenceFrame::LocalWorldAligned, &mut j);
            calc_mass_matrix(&arm, &mut data);
            black_box((&j, &data.mass_matrix));
        })
    });

    c.bench_function("baxter_arm_fk", |b| {
        b.iter(|| calc_joint_kinematics(&arm, &mut data, black_box(&Q)))
    });
    c.bench_function("baxter_arm_crba", |b| {
        b.iter(|| {
            calc_mass_matrix(&arm, &mut data);
            black_box(&data.mass_matrix);
        })
    });

    let chain = full.chain("torso", &hand).unwrap();
    let mut q = vec![0.0; full.num_dofs()];
    for (k, &d) in chain.dofs().iter().enumerate() {
        q[d] = Q[k];
    }
    let mut data = Data::new(&full);
    let mut jc = DMatrix::zeros(6, 7);
    c.bench_function("baxter_full_fk_chain_jacobian_crba", |b| {
        b.iter(|| {
            calc_joint_kinematics(&full, &mut data, black_box(&q));
            calc_chain_jacobian(
                &full,
                &data,
                &chain,
                ReferenceFrame::LocalWorldAligned,
                &mut jc,
            );
            calc_mass_matrix(&full, &mut data);
            black_box((&jc, &data.mass_matrix));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
