//! Simulator speed: steps per second of the shoeshine scene (both Baxter arms, 24 × 8 cloth held over a shoe on a table), of the Panda wipe scene (the hand pressed on a table by a Cartesian spring, wiping along y, with a force/torque sensor at the hand) and their sim-time / wall-time ratios.

#[path = "../tests/support/robots.rs"]
mod robots;

use criterion::Criterion;
use imp::backends::sim::{RigidSpec, ShoeshineLayout, SimConfig, SimWorld, shoeshine_scene};
use imp::model::{Data, Model, ReferenceFrame, calc_forward_kinematics, calc_frame_jacobian};
use nalgebra::{DMatrix, Rotation3, Vector3};
use std::hint::black_box;
use std::time::Instant;

/// Baxter at the nominal pose, grippers closed on a cloth over the shoe, joint PD tracking a
/// buffing-like motion (hands lowered, shoulders swinging sideways at 1.25 Hz).
struct Scene {
    sim: SimWorld,
    q0: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    lower: Vec<f64>,
    swing: Vec<f64>,
}

impl Scene {
    fn new(config: SimConfig, with_cloth: bool) -> Scene {
        let mut sim = SimWorld::load(&robots::baxter_urdf(), config).expect("load Baxter");
        let names = sim.joint_names().to_vec();
        let q0: Vec<f64> = names
            .iter()
            .map(|n| robots::baxter_nominal_angle(n).unwrap_or(0.0))
            .collect();
        let n = q0.len();
        sim.set_state(&q0, &vec![0.0; n]).expect("set state");
        if with_cloth {
            shoeshine_scene(
                &mut sim,
                &robots::layout_for(&robots::baxter_urdf(), ShoeshineLayout::cloth_at_hands()),
            )
            .expect("scene");
            sim.set_gripper("left_gripper", true).expect("grip");
            sim.set_gripper("right_gripper", true).expect("grip");
        }
        let lower = names
            .iter()
            .map(|n| if n.ends_with("_s1") { 0.12 } else { 0.0 })
            .collect();
        let swing = names
            .iter()
            .map(|n| if n.ends_with("_s0") { 0.07 } else { 0.0 })
            .collect();
        let mut scene = Scene {
            sim,
            q0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            lower,
            swing,
        };
        // Settle: lower the cloth onto the shoe.
        scene.steps(1000);
        scene
    }

    fn steps(&mut self, n: usize) {
        for _ in 0..n {
            self.sim
                .read_state(&mut self.q, &mut self.qd)
                .expect("read");
            let t = self.sim.time();
            let ramp = (t / 0.5).min(1.0);
            let s = (std::f64::consts::TAU * 1.25 * t).sin();
            for k in 0..self.q.len() {
                let target = self.q0[k] + ramp * (self.lower[k] + self.swing[k] * s);
                self.tau[k] = 80.0 * (target - self.q[k]) - 8.0 * self.qd[k];
            }
            self.sim.set_torques(&self.tau).expect("torques");
            self.sim.step().expect("step");
        }
    }
}

/// The Panda (example-robot-data) at its ready pose, its TCP pressed 2 cm into a table by a
/// Cartesian spring (1000 N/m) and wiping ±10 cm along y at 0.5 Hz, with a force/torque sensor
/// at the TCP.
struct PandaWipe {
    sim: SimWorld,
    model: Model,
    data: Data,
    dofs: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    q_model: Vec<f64>,
    jac: DMatrix<f64>,
    tau: Vec<f64>,
    x0: Vector3<f64>,
    r0: Rotation3<f64>,
    top: f64,
}

const TCP: &str = "panda_hand_tcp";

impl PandaWipe {
    fn new() -> PandaWipe {
        let urdf = robots::panda_urdf();
        let mut sim =
            SimWorld::load(&urdf, SimConfig::default().without_armature()).expect("load Panda");
        let names: Vec<String> = (1..=7).map(|k| format!("panda_joint{k}")).collect();
        sim.set_joint_order(&names).expect("joints");
        sim.set_state(&[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], &[0.0; 7])
            .expect("ready pose");
        sim.add_ft_sensor(TCP).expect("sensor");
        let model = Model::from_urdf_file(&urdf).expect("model");
        let dofs = names
            .iter()
            .map(|n| model.dof_index(n).expect("dof"))
            .collect();
        let pose = sim.frame_pose(TCP).expect("tcp");
        let x0 = pose.translation.vector;
        let top = x0.z - 0.03;
        sim.add_rigid(&RigidSpec::table([x0.x, x0.y, top], [0.12, 0.2, 0.02]))
            .expect("table");
        let nd = model.num_dofs();
        let mut scene = PandaWipe {
            sim,
            data: Data::new(&model),
            dofs,
            q: vec![0.0; 7],
            qd: vec![0.0; 7],
            q_model: vec![0.0; nd],
            jac: DMatrix::zeros(6, nd),
            tau: vec![0.0; 7],
            x0,
            r0: pose.rotation.to_rotation_matrix(),
            top,
            model,
        };
        // Press down onto the table before wiping.
        scene.steps(1000);
        scene
    }

    fn steps(&mut self, n: usize) {
        let frame = self.model.find_frame(TCP).expect("tcp frame");
        for _ in 0..n {
            let t = self.sim.time();
            self.sim
                .read_state(&mut self.q, &mut self.qd)
                .expect("read");
            for (i, &d) in self.dofs.iter().enumerate() {
                self.q_model[d] = self.q[i];
            }
            calc_forward_kinematics(&self.model, &mut self.data, &self.q_model);
            calc_frame_jacobian(
                &self.model,
                &self.data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jac,
            );
            let pose = self.sim.frame_pose(TCP).expect("tcp");
            let wipe = if t > 1.0 {
                0.1 * (std::f64::consts::PI * (t - 1.0)).sin()
            } else {
                0.0
            };
            let z_ref = (self.x0.z - 0.1 * t).max(self.top - 0.02);
            let x_ref = Vector3::new(self.x0.x, self.x0.y + wipe, z_ref);
            let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
            for (i, &d) in self.dofs.iter().enumerate() {
                for a in 0..3 {
                    v[a] += self.jac[(a, d)] * self.qd[i];
                    w[a] += self.jac[(a + 3, d)] * self.qd[i];
                }
            }
            let f = (x_ref - pose.translation.vector) * 1000.0 - v * 110.0;
            let e_r = (self.r0 * pose.rotation.to_rotation_matrix().transpose()).scaled_axis();
            let m = e_r * 60.0 - w * 6.0;
            for (i, &d) in self.dofs.iter().enumerate() {
                let mut tau = -0.5 * self.qd[i];
                for a in 0..3 {
                    tau += self.jac[(a, d)] * f[a] + self.jac[(a + 3, d)] * m[a];
                }
                self.tau[i] = tau;
            }
            self.sim.set_torques(&self.tau).expect("torques");
            self.sim.step().expect("step");
        }
    }
}

fn report(label: &str, steps: usize, wall: f64, dt: f64) {
    let sim_time = steps as f64 * dt;
    eprintln!(
        "{label}: {:.0} steps/s, sim_time/wall_time = {:.2}",
        steps as f64 / wall,
        sim_time / wall
    );
}

fn ratio(label: &str, config: SimConfig, with_cloth: bool) {
    let mut scene = Scene::new(config, with_cloth);
    let steps = 5000;
    let start = Instant::now();
    scene.steps(steps);
    let wall = start.elapsed().as_secs_f64();
    let sim_time = steps as f64 * scene.sim.dt();
    eprintln!(
        "{label}: {:.0} steps/s, sim_time/wall_time = {:.2}",
        steps as f64 / wall,
        sim_time / wall
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let mut group = c.benchmark_group("sim");
    group.sample_size(20);
    for (label, config, cloth) in [
        ("shoeshine_100_steps", robots::baxter_sim_config(), true),
        (
            "shoeshine_100_steps_rapier_default_iterations",
            SimConfig {
                num_solver_iterations: 4,
                num_internal_pgs_iterations: 1,
                ..robots::baxter_sim_config()
            },
            true,
        ),
        ("robot_only_100_steps", robots::baxter_sim_config(), false),
    ] {
        let mut scene = Scene::new(config, cloth);
        group.bench_function(label, |b| b.iter(|| black_box(&mut scene).steps(100)));
    }
    let mut wipe = PandaWipe::new();
    group.bench_function("panda_wipe_1_step", |b| {
        b.iter(|| black_box(&mut wipe).steps(1))
    });
    group.finish();
    ratio("shoeshine", robots::baxter_sim_config(), true);
    ratio("robot only", robots::baxter_sim_config(), false);
    let mut wipe = PandaWipe::new();
    let start = Instant::now();
    wipe.steps(5000);
    let force = wipe
        .sim
        .tip_wrench(TCP)
        .map(|w| w.force.z)
        .unwrap_or(f64::NAN);
    report(
        "panda wipe",
        5000,
        start.elapsed().as_secs_f64(),
        wipe.sim.dt(),
    );
    let z = wipe
        .sim
        .frame_pose(TCP)
        .map(|p| p.translation.z)
        .unwrap_or(f64::NAN);
    // The fingertips reach ~1 cm below the TCP, so the spring is longer than its 2 cm setting.
    let spring = 1000.0 * (z - (wipe.top - 0.02));
    eprintln!("panda wipe: sensor force z after 6 s = {force:.2} N, spring K·Δz = {spring:.2} N");
    c.final_summary();
}
