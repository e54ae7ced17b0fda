//! A counting global allocator proves that the per-tick model computations (FK, Jacobians,
//! CRBA, RNEA, gravity, pseudo-inverse, endpoint inertia) allocate nothing after `Data::new`.

mod model_support;

use imp::model::linalg::{
    TaskWorkspace, calc_condition_number, calc_endpoint_mass_matrix, calc_pinv,
};
use imp::model::{
    Data, Model, ReferenceFrame, calc_chain_jacobian, calc_chain_placement, calc_chain_pose,
    calc_coriolis, calc_forward_kinematics, calc_frame_jacobian, calc_gravity, calc_mass_matrix,
    calc_rnea,
};
use nalgebra::DMatrix;
#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count_allocs;

#[test]
fn issue_3_counter_sees_allocations() {
    let n = count_allocs(|| {
        let v: Vec<f64> = vec![1.0; 100];
        std::hint::black_box(v);
    });
    assert!(n >= 1, "the counting allocator must see a Vec allocation");
}

#[test]
fn issue_3_model_tick_allocates_nothing() {
    let path = model_support::baxter_urdf();
    let model = Model::from_urdf_file(&path).unwrap();
    let hand = model_support::robots::baxter_hand(&path, "left");
    let chain = model.chain("torso", &hand).unwrap();
    let frame = model.find_frame("right_gripper").unwrap();
    let mut data = Data::new(&model);
    let nd = model.num_dofs();
    let mut j_full = DMatrix::zeros(6, nd);
    let mut j_chain = DMatrix::zeros(6, chain.num_dofs());
    let mut j_pinv = DMatrix::zeros(chain.num_dofs(), 6);
    let mut m_chain = DMatrix::zeros(chain.num_dofs(), chain.num_dofs());
    let mut m_x = DMatrix::zeros(6, 6);
    let mut ws = TaskWorkspace::new(chain.num_dofs(), 6);
    let ir = [0.6, 0.6, 0.6, 0.6, 0.044, 0.044, 0.044];
    let mut q = vec![0.0; nd];
    let v = vec![0.3; nd];
    let a = vec![-0.2; nd];
    let mut tick = |k: usize, q: &mut Vec<f64>| {
        for (i, qi) in q.iter_mut().enumerate() {
            *qi = 0.3 * ((k + i) as f64 * 0.7).sin();
        }
        calc_forward_kinematics(&model, &mut data, q);
        calc_frame_jacobian(
            &model,
            &data,
            frame,
            ReferenceFrame::LocalWorldAligned,
            &mut j_full,
        );
        calc_frame_jacobian(&model, &data, frame, ReferenceFrame::Local, &mut j_full);
        calc_chain_jacobian(
            &model,
            &data,
            &chain,
            ReferenceFrame::LocalWorldAligned,
            &mut j_chain,
        );
        std::hint::black_box(calc_chain_pose(&data, &chain));
        std::hint::black_box(calc_chain_placement(&model, &data, &chain));
        calc_mass_matrix(&model, &mut data);
        chain.gather_matrix(&data.mass_matrix, &mut m_chain);
        calc_endpoint_mass_matrix(&m_chain, Some(&ir), &j_chain, &mut ws, &mut m_x).unwrap();
        calc_pinv(&j_chain, None, &mut j_pinv);
        std::hint::black_box(calc_condition_number(&j_chain));
        calc_rnea(&model, &mut data, &v, &a);
        calc_coriolis(&model, &mut data, &v);
        calc_gravity(&model, &mut data);
    };
    tick(0, &mut q); // warm-up outside the count
    let n = count_allocs(|| {
        for k in 1..200 {
            tick(k, &mut q);
        }
    });
    assert_eq!(n, 0, "the model tick allocated {n} times in 199 ticks");
}
