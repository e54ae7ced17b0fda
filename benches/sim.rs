//! Simulator speed: steps per second of the shoeshine scene (both Baxter arms, 24 × 8 cloth held over a shoe on a table) and the sim-time / wall-time ratio.

#[path = "../tests/support/robots.rs"]
mod robots;

use criterion::Criterion;
use imp::backends::sim::{ShoeshineLayout, SimConfig, SimWorld, shoeshine_scene};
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
    group.finish();
    ratio("shoeshine", robots::baxter_sim_config(), true);
    ratio("robot only", robots::baxter_sim_config(), false);
    c.final_summary();
}
