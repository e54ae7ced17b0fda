//! Simulator scene objects: the bolted bar's chain closure, the cloth (grasp, release, tear, contact and grip probes), disturbances and object removal.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use imp::backends::sim::{
    BarSpec, ClothSpec, Disturbance, LinkKind, RigidSpec, ShoeshineLayout, SimConfig, SimWorld,
    shoeshine_scene,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn nominal(name: &str) -> f64 {
    robots::baxter_nominal_angle(name).unwrap_or(0.0)
}

/// A Baxter at the nominal pose with a joint PD hold around a moving target.
struct Rig {
    sim: SimWorld,
    q0: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

impl Rig {
    fn new(config: SimConfig) -> Rig {
        let mut sim = SimWorld::load(&robots::baxter_urdf(), config).unwrap();
        let q0: Vec<f64> = sim.joint_names().iter().map(|n| nominal(n)).collect();
        let n = q0.len();
        sim.set_state(&q0, &vec![0.0; n]).unwrap();
        Rig {
            sim,
            q0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
        }
    }

    /// One step of PD hold towards q0 + offset(name).
    fn step_pd(&mut self, offset: impl Fn(&str, f64) -> f64) {
        self.sim.read_state(&mut self.q, &mut self.qd).unwrap();
        let t = self.sim.time();
        for k in 0..self.q.len() {
            let name = &self.sim.joint_names()[k];
            let target = self.q0[k] + offset(name, t);
            self.tau[k] = 80.0 * (target - self.q[k]) - 8.0 * self.qd[k];
        }
        self.sim.set_torques(&self.tau).unwrap();
        self.sim.step().unwrap();
    }

    fn run(&mut self, seconds: f64, offset: impl Fn(&str, f64) -> f64 + Copy) {
        let steps = (seconds / self.sim.dt()).round() as usize;
        for _ in 0..steps {
            self.step_pd(offset);
        }
    }
}

fn hold(_: &str, _: f64) -> f64 {
    0.0
}

/// Both shoulders pitch together (a motion the bar allows) at 0.5 Hz.
fn nod(name: &str, t: f64) -> f64 {
    if name.ends_with("s1") {
        0.15 * (std::f64::consts::TAU * 0.5 * t).sin()
    } else {
        0.0
    }
}

#[test]
fn nominal_pose_puts_the_endpoints_where_the_thesis_says() {
    let rig = Rig::new(robots::baxter_sim_config());
    // Table 4.1's endpoint is the hand frame; the gripper sits further along x (2.5 cm in the
    // thesis's file, at the finger tips in hpp-baxter's).
    let reach = robots::gripper_extra_reach(&robots::baxter_urdf());
    for (frame, y) in [("left_gripper", 0.135), ("right_gripper", -0.135)] {
        let p = rig.sim.frame_pose(frame).unwrap().translation.vector;
        assert!(
            (p - Vector3::new(0.80 + reach, y, 0.211)).norm() < 0.03,
            "{frame} at {p:?}"
        );
    }
}

/// The default shoeshine layout, placed for this Baxter's grippers.
fn layout() -> ShoeshineLayout {
    robots::layout_for(&robots::baxter_urdf(), ShoeshineLayout::default())
}

fn closure_run(solver_iterations: usize, pgs_iterations: usize) -> (f64, f64) {
    let mut rig = Rig::new(SimConfig {
        num_solver_iterations: solver_iterations,
        num_internal_pgs_iterations: pgs_iterations,
        ..robots::baxter_sim_config()
    });
    let bar = rig
        .sim
        .add_bar(&robots::bar_for(&robots::baxter_urdf()))
        .unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..4000 {
        rig.step_pd(nod);
        let (lin, ang) = rig.sim.closure_error(bar).unwrap();
        worst = (worst.0.max(lin), worst.1.max(ang));
    }
    worst
}

#[test]
fn bolted_bar_keeps_the_chain_closed_under_motion() {
    let d = robots::baxter_sim_config();
    let (lin, ang) = closure_run(d.num_solver_iterations, d.num_internal_pgs_iterations);
    eprintln!(
        "bar closure with the default {} × {} iterations: {lin:.2e} m, {ang:.2e} rad",
        d.num_solver_iterations, d.num_internal_pgs_iterations
    );
    assert!(lin < 2e-3, "closure position error {lin} m");
    assert!(ang < 2e-2, "closure orientation error {ang} rad");
    let (lin8, ang8) = closure_run(1, 8);
    eprintln!("bar closure with 8 internal PGS iterations: {lin8:.2e} m, {ang8:.2e} rad");
    let (lin_d, ang_d) = closure_run(4, 1);
    eprintln!("bar closure with Rapier's default 4 × 1 iterations: {lin_d:.2e} m, {ang_d:.2e} rad");
    let (lin1, ang1) = closure_run(1, 1);
    eprintln!("bar closure with a single iteration: {lin1:.2e} m, {ang1:.2e} rad");
    assert!(
        lin1 > 2.0 * lin8,
        "the closure error depends on the solver iterations"
    );
}

/// A cloth hanging below the left gripper, corner row near the gripper.
fn hanging_cloth(rig: &mut Rig, tear_stretch: Option<f64>) -> imp::backends::sim::ObjectId {
    let g = rig
        .sim
        .frame_pose("left_gripper")
        .unwrap()
        .translation
        .vector;
    let spec = ClothSpec {
        num_u: 12,
        num_v: 6,
        // Vertical sheet: cloth x along world -z, y along world y, top row at the gripper.
        pose: Isometry3::from_parts(
            Translation3::new(g.x, g.y - 0.05, g.z),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        ),
        tear_stretch,
        ..ClothSpec::default()
    };
    rig.sim.add_cloth(&spec).unwrap()
}

fn cloth_mean_z(sim: &SimWorld, id: imp::backends::sim::ObjectId) -> f64 {
    let mut pts = Vec::new();
    sim.cloth_points(id, &mut pts).unwrap();
    pts.iter().map(|p| p.z).sum::<f64>() / pts.len() as f64
}

#[test]
fn gripper_holds_the_cloth_weight_and_release_drops_it() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let cloth = hanging_cloth(&mut rig, None);
    let held = rig.sim.set_gripper("left_gripper", true).unwrap();
    assert!(held >= 2, "held {held} particles");
    // An open gripper elsewhere holds nothing.
    assert_eq!(rig.sim.set_gripper("right_gripper", true).unwrap(), 0);
    rig.run(2.0, hold);
    let weight = ClothSpec::default().mass * 9.81;
    let mut sum = Vector3::zeros();
    let n = 500;
    for _ in 0..n {
        rig.step_pd(hold);
        sum += rig.sim.grip_force_vector("left_gripper").unwrap();
    }
    let mean = sum / n as f64;
    eprintln!("mean grip force {mean:?} vs weight {weight}");
    // The gripper carries the cloth: the force it applies is upward and equals the weight.
    assert!((mean.z - weight).abs() < 0.15 * weight, "{mean:?}");
    assert!(mean.xy().norm() < 0.2 * weight);
    assert!((rig.sim.grip_force("left_gripper").unwrap() - weight).abs() < 0.5 * weight);
    let z_held = cloth_mean_z(&rig.sim, cloth);
    rig.sim
        .disturb(&Disturbance::Release {
            gripper: "left_gripper".into(),
        })
        .unwrap();
    assert_eq!(rig.sim.num_held("left_gripper").unwrap(), 0);
    rig.run(0.3, hold);
    let z_dropped = cloth_mean_z(&rig.sim, cloth);
    // Free fall for 0.3 s: about 0.44 m.
    assert!(z_held - z_dropped > 0.3, "{z_held} -> {z_dropped}");
    assert_eq!(rig.sim.grip_force("left_gripper").unwrap(), 0.0);
}

#[test]
fn overloaded_grip_and_overstretched_links_tear_without_crashing() {
    let mut rig = Rig::new(SimConfig {
        grip_tear_force: 0.3,
        ..robots::baxter_sim_config()
    });
    let cloth = hanging_cloth(&mut rig, Some(1.5));
    let held = rig.sim.set_gripper("left_gripper", true).unwrap();
    assert!(held >= 2);
    rig.run(1.5, hold);
    assert!(rig.sim.num_torn_grips() >= 1, "some grip tore free");
    assert!(rig.sim.num_held("left_gripper").unwrap() < held);
    // Yank a cloth with weak links: a fast push on the arm while the cloth is held.
    let mut rig = Rig::new(robots::baxter_sim_config());
    let cloth2 = hanging_cloth(&mut rig, Some(1.3));
    rig.sim.set_gripper("left_gripper", true).unwrap();
    rig.sim
        .disturb(&Disturbance::Push {
            frame: "left_wrist".into(),
            force: [0.0, 0.0, 400.0],
            duration: 0.1,
        })
        .unwrap();
    rig.run(1.0, hold);
    let (num, broken) = rig.sim.cloth_links(cloth2, LinkKind::Structural).unwrap();
    eprintln!("broken structural links: {broken}/{num}");
    assert!(broken > 0);
    let mut pts = Vec::new();
    rig.sim.cloth_points(cloth2, &mut pts).unwrap();
    assert!(pts.iter().all(|p| p.coords.iter().all(|v| v.is_finite())));
    let _ = cloth;
}

#[test]
fn cloth_on_the_shoe_presses_with_part_of_its_weight() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let table_z = 0.0;
    let table = rig
        .sim
        .add_rigid(&RigidSpec::table([0.8, 0.0, table_z], [0.3, 0.4, 0.02]))
        .unwrap();
    let mut shoe = RigidSpec::shoe(0.8, 0.0, table_z);
    shoe.mass = None;
    let shoe = rig.sim.add_rigid(&shoe).unwrap();
    // A flat cloth 2 cm above the shoe top, wider than the shoe: it drapes over it.
    let spec = ClothSpec {
        // Long side across the shoe (along y), draping down both sides onto the table.
        pose: Isometry3::from_parts(
            Translation3::new(0.8 + 0.07, -0.23, table_z + 0.10 + 0.02),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        ),
        ..ClothSpec::default()
    };
    let cloth = rig.sim.add_cloth(&spec).unwrap();
    assert!(rig.sim.contact_normal_force(cloth, shoe).unwrap() == 0.0);
    rig.run(2.0, hold);
    let (mut on_shoe, mut on_table) = (0.0, 0.0);
    let n = 500;
    for _ in 0..n {
        rig.step_pd(hold);
        on_shoe += rig.sim.contact_normal_force(cloth, shoe).unwrap() / n as f64;
        on_table += rig.sim.contact_normal_force(cloth, table).unwrap() / n as f64;
    }
    let weight = spec.mass * 9.81;
    eprintln!("cloth on shoe {on_shoe:.3} N, on table {on_table:.3} N, weight {weight:.3} N");
    assert!(on_shoe > 0.1 * weight && on_shoe < weight);
    assert!(on_table > 0.1 * weight);
    assert!((on_shoe + on_table - weight).abs() < 0.15 * weight);
    assert_eq!(
        rig.sim.contact_normal_force(cloth, cloth).unwrap(),
        0.0,
        "particles do not collide with each other"
    );
}

#[test]
fn two_grippers_stretch_the_cloth_and_tension_is_positive() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let l = rig
        .sim
        .frame_pose("left_gripper")
        .unwrap()
        .translation
        .vector;
    let r = rig
        .sim
        .frame_pose("right_gripper")
        .unwrap()
        .translation
        .vector;
    // Cloth strip along y from the right gripper to the left one, slightly slack.
    let spec = ClothSpec {
        num_u: 16,
        num_v: 3,
        spacing: [(l.y - r.y) / 15.0, 0.02],
        pose: Isometry3::from_parts(
            Translation3::new(r.x + 0.02, r.y, r.z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        ),
        ..ClothSpec::default()
    };
    rig.sim.add_cloth(&spec).unwrap();
    assert!(rig.sim.set_gripper("left_gripper", true).unwrap() > 0);
    assert!(rig.sim.set_gripper("right_gripper", true).unwrap() > 0);
    rig.run(0.5, hold);
    let slack = rig
        .sim
        .cloth_tension("left_gripper", "right_gripper")
        .unwrap();
    // Pull the hands apart by rolling the shoulders outward.
    let apart = |name: &str, t: f64| {
        let s = (t - 0.5).clamp(0.0, 1.0);
        if name == "left_s0" {
            0.15 * s
        } else if name == "right_s0" {
            -0.15 * s
        } else {
            0.0
        }
    };
    rig.run(1.5, apart);
    let mut taut = 0.0;
    for _ in 0..200 {
        rig.step_pd(apart);
        taut += rig
            .sim
            .cloth_tension("left_gripper", "right_gripper")
            .unwrap()
            / 200.0;
    }
    eprintln!("tension slack {slack:.3} N, taut {taut:.3} N");
    assert!(taut > 1.0, "taut cloth tension {taut}");
    assert!(taut > slack + 0.5);
}

#[test]
fn push_disturbance_moves_the_arm_and_it_returns() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let start = rig
        .sim
        .frame_pose("left_gripper")
        .unwrap()
        .translation
        .vector;
    rig.sim
        .disturb(&Disturbance::Push {
            frame: "left_wrist".into(),
            force: [0.0, 50.0, 0.0],
            duration: 0.3,
        })
        .unwrap();
    let mut peak = 0.0f64;
    for _ in 0..300 {
        rig.step_pd(hold);
        let p = rig
            .sim
            .frame_pose("left_gripper")
            .unwrap()
            .translation
            .vector;
        peak = peak.max((p - start).norm());
    }
    rig.run(3.0, hold);
    let end = rig
        .sim
        .frame_pose("left_gripper")
        .unwrap()
        .translation
        .vector;
    eprintln!(
        "push: peak displacement {peak:.4} m, final {:.5} m",
        (end - start).norm()
    );
    assert!(peak > 0.01, "the push moved the hand ({peak} m)");
    assert!((end - start).norm() < 0.2 * peak, "the hand came back");
    assert!(
        rig.sim
            .disturb(&Disturbance::Push {
                frame: "nope".into(),
                force: [0.0; 3],
                duration: 0.1
            })
            .is_err()
    );
}

#[test]
fn removing_the_shoe_leaves_a_working_scene() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let ids = shoeshine_scene(&mut rig.sim, &layout()).unwrap();
    rig.run(0.3, hold);
    assert!(rig.sim.contact_normal_force(ids.cloth, ids.table).unwrap() > 0.0);
    rig.sim
        .disturb(&Disturbance::Remove {
            object: "shoe".into(),
        })
        .unwrap();
    assert!(rig.sim.object_id("shoe").is_err());
    assert_eq!(
        rig.sim
            .contact_normal_force(ids.cloth, ids.shoe)
            .unwrap_err()
            .code(),
        "imp::sim::unknown-object"
    );
    assert!(rig.sim.remove_object(ids.shoe).is_err());
    assert!(
        rig.sim
            .disturb(&Disturbance::Remove {
                object: "shoe".into()
            })
            .is_err()
    );
    rig.run(0.3, hold);
    assert_eq!(rig.sim.object_names(), vec!["table", "cloth"]);
    // Removing a held cloth releases the gripper.
    rig.sim.remove_object(ids.cloth).unwrap();
    rig.run(0.1, hold);
}

#[test]
fn bad_scene_specs_are_errors() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let mut spec = ClothSpec {
        mass: -1.0,
        ..ClothSpec::default()
    };
    assert_eq!(
        rig.sim.add_cloth(&spec).unwrap_err().code(),
        "imp::sim::bad-config"
    );
    spec = ClothSpec {
        num_u: 1,
        ..ClothSpec::default()
    };
    assert!(rig.sim.add_cloth(&spec).is_err());
    let mut shoe = RigidSpec::shoe(0.8, 0.0, 0.0);
    shoe.mass = Some(f64::NAN);
    assert!(rig.sim.add_rigid(&shoe).is_err());
    let bar = BarSpec {
        frame_a: "nope".into(),
        ..BarSpec::default()
    };
    assert_eq!(
        rig.sim.add_bar(&bar).unwrap_err().code(),
        "imp::sim::unknown-frame"
    );
    rig.sim.add_rigid(&RigidSpec::shoe(0.8, 0.0, 0.0)).unwrap();
    assert!(
        rig.sim.add_rigid(&RigidSpec::shoe(0.8, 0.0, 0.0)).is_err(),
        "duplicate name"
    );
    assert!(rig.sim.set_gripper("nope", true).is_err());
    assert!(rig.sim.grip_force("nope").is_err());
    assert!(rig.sim.num_held("nope").is_err());
    assert!(rig.sim.cloth_tension("left_gripper", "nope").is_err());
    let _ = Point3::<f64>::origin();
}

fn shoeshine_hash(seed: u64) -> u64 {
    let mut rig = Rig::new(SimConfig {
        seed,
        ..robots::baxter_sim_config()
    });
    shoeshine_scene(&mut rig.sim, &layout()).unwrap();
    rig.run(0.3, nod);
    rig.sim.state_hash()
}

#[test]
fn shoeshine_scene_is_deterministic_for_a_seed() {
    let a = shoeshine_hash(3);
    assert_eq!(a, shoeshine_hash(3));
    assert_ne!(a, shoeshine_hash(4), "the seed changes the cloth jitter");
}

#[test]
fn buffing_over_the_shoe_presses_the_cloth_on_it_and_keeps_it_taut() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let ids = shoeshine_scene(
        &mut rig.sim,
        &robots::layout_for(&robots::baxter_urdf(), ShoeshineLayout::cloth_at_hands()),
    )
    .unwrap();
    assert!(rig.sim.set_gripper("left_gripper", true).unwrap() > 0);
    assert!(rig.sim.set_gripper("right_gripper", true).unwrap() > 0);
    // Lower the hands past the shoe top, then swing both shoulders sideways at 1.25 Hz.
    let buff = |name: &str, t: f64| {
        let ramp = (t / 0.5).min(1.0);
        let s = (std::f64::consts::TAU * 1.25 * t).sin();
        if name.ends_with("_s1") {
            0.12 * ramp
        } else if name.ends_with("_s0") {
            0.07 * ramp * s
        } else {
            0.0
        }
    };
    rig.run(1.0, buff);
    let (mut force, mut tension) = (0.0, 0.0);
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = 2000;
    for _ in 0..n {
        rig.step_pd(buff);
        force += rig.sim.contact_normal_force(ids.cloth, ids.shoe).unwrap() / n as f64;
        tension += rig
            .sim
            .cloth_tension("left_gripper", "right_gripper")
            .unwrap()
            / n as f64;
        let l = rig
            .sim
            .frame_pose("left_gripper")
            .unwrap()
            .translation
            .vector;
        let r = rig
            .sim
            .frame_pose("right_gripper")
            .unwrap()
            .translation
            .vector;
        let mid = 0.5 * (l.y + r.y);
        y_min = y_min.min(mid);
        y_max = y_max.max(mid);
    }
    eprintln!(
        "buffing: mean shoe normal force {force:.2} N, mean tension {tension:.2} N, stroke {:.3} m",
        y_max - y_min
    );
    assert!(force > 0.5, "the cloth presses on the shoe ({force} N)");
    assert!(tension > 0.0, "the cloth stays taut ({tension} N)");
    assert!(y_max - y_min > 0.05);
    assert_eq!(rig.sim.num_torn_grips(), 0);
    assert_eq!(rig.sim.cloth_num_broken_links(ids.cloth).unwrap(), 0);
}

#[test]
fn cloth_resting_on_the_table_weighs_its_weight() {
    let mut rig = Rig::new(robots::baxter_sim_config());
    let layout = layout();
    let ids = shoeshine_scene(&mut rig.sim, &layout).unwrap();
    rig.run(1.5, hold);
    let n = 500;
    let mut on_table = 0.0;
    for _ in 0..n {
        rig.step_pd(hold);
        on_table += rig.sim.contact_normal_force(ids.cloth, ids.table).unwrap() / n as f64;
    }
    let weight = layout.cloth.mass * 9.81;
    eprintln!("cloth on the table: {on_table:.4} N, weight {weight:.4} N");
    assert!((on_table - weight).abs() < 0.05 * weight);
    assert_eq!(
        rig.sim.contact_normal_force(ids.cloth, ids.shoe).unwrap(),
        0.0
    );
}

#[test]
fn a_4_ms_control_period_runs_in_1_ms_substeps_and_still_holds_the_cloth() {
    let mut rig = Rig::new(SimConfig {
        dt: 4e-3,
        ..robots::baxter_sim_config()
    });
    assert_eq!(rig.sim.substeps(), (4, 1e-3));
    hanging_cloth(&mut rig, None);
    assert!(rig.sim.set_gripper("left_gripper", true).unwrap() >= 2);
    rig.run(2.0, hold);
    assert_eq!(rig.sim.num_steps(), 500);
    assert!((rig.sim.time() - 2.0).abs() < 1e-9);
    let n = 100;
    let mut z = 0.0;
    for _ in 0..n {
        rig.step_pd(hold);
        z += rig.sim.grip_force_vector("left_gripper").unwrap().z / n as f64;
    }
    let weight = ClothSpec::default().mass * 9.81;
    assert!((z - weight).abs() < 0.15 * weight, "{z} vs {weight}");
}

/// A 2 × 2 cloth of 0.25 g particles without links (each particle on its own), its corner at
/// `corner`.
fn loose_particles(corner: [f64; 3]) -> ClothSpec {
    ClothSpec {
        name: "patch".into(),
        pose: Isometry3::translation(corner[0], corner[1], corner[2]),
        num_u: 2,
        num_v: 2,
        mass: 0.001,
        stretch_stiffness: 0.0,
        shear_stiffness: 0.0,
        bend_stiffness: 0.0,
        ..ClothSpec::default()
    }
}

/// The cloth's particles are not Rapier bodies, but they keep Rapier's soft contact: under a
/// heavy load a particle resting on a table sinks into it as deep as a Rapier body does
/// (Rapier's static contact softness, 60 Hz: about g / (2π·60 Hz)² for any mass). A rigid
/// projection of the particles out of the table would leave them on its surface.
#[test]
fn issue_16_a_cloth_particle_sinks_into_a_table_as_deep_as_a_rapier_body() {
    let config = SimConfig {
        gravity: [0.0, 0.0, -300.0],
        ..robots::baxter_sim_config()
    };
    let mut rig = Rig::new(config);
    rig.sim
        .add_rigid(&RigidSpec::table([0.8, 0.4, 0.0], [0.3, 0.3, 0.02]))
        .unwrap();
    let block = rig
        .sim
        .add_rigid(&RigidSpec::cuboid(
            "block",
            [0.65, 0.4, 0.01],
            [0.02, 0.02, 0.02],
            Some(0.01),
        ))
        .unwrap();
    let spec = loose_particles([0.9, 0.4, 0.008]);
    let cloth = rig.sim.add_cloth(&spec).unwrap();
    rig.run(1.0, hold);
    let block_sink = 0.01 - rig.sim.object_pose(block).unwrap().translation.z;
    let particle_sink = spec.particle_radius - cloth_mean_z(&rig.sim, cloth);
    let expected = 300.0 / (std::f64::consts::TAU * 60.0).powi(2);
    eprintln!(
        "block sinks {:.3} mm, cloth particles {:.3} mm (g/ω² = {:.3} mm)",
        block_sink * 1e3,
        particle_sink * 1e3,
        expected * 1e3
    );
    assert!(block_sink > 0.5 * expected, "the Rapier body sinks");
    assert!(
        (particle_sink - block_sink).abs() < 0.15 * block_sink,
        "particles sink {particle_sink} m, the Rapier body {block_sink} m"
    );
}

/// Rapier's Coulomb friction for the particles: on a table under a tilted gravity (an incline
/// of tan θ = 0.8 against the combined coefficient 0.7 of the cloth's 0.6 and the table's 0.8)
/// a particle slides as far as a Rapier block does, and under tan θ = 0.6 neither moves.
#[test]
fn issue_16_a_cloth_particle_slides_under_friction_as_a_rapier_body() {
    for (tan, moves) in [(0.8, true), (0.6, false)] {
        let g = 9.81_f64;
        let theta = f64::atan(tan);
        let config = SimConfig {
            gravity: [g * theta.sin(), 0.0, -g * theta.cos()],
            ..robots::baxter_sim_config()
        };
        let mut rig = Rig::new(config);
        rig.sim
            .add_rigid(&RigidSpec::table([0.8, 0.4, 0.0], [0.3, 0.3, 0.02]))
            .unwrap();
        let mut block =
            RigidSpec::cuboid("block", [0.6, 0.3, 0.01], [0.02, 0.02, 0.02], Some(0.01));
        block.friction = 0.6;
        let block = rig.sim.add_rigid(&block).unwrap();
        let spec = loose_particles([0.6, 0.45, 0.008]);
        let cloth = rig.sim.add_cloth(&spec).unwrap();
        let mut pts = Vec::new();
        rig.sim.cloth_points(cloth, &mut pts).unwrap();
        let (x_block, x_cloth) = (
            rig.sim.object_pose(block).unwrap().translation.x,
            pts.iter().map(|p| p.x).sum::<f64>() / pts.len() as f64,
        );
        rig.run(0.5, hold);
        rig.sim.cloth_points(cloth, &mut pts).unwrap();
        let block_slid = rig.sim.object_pose(block).unwrap().translation.x - x_block;
        let cloth_slid = pts.iter().map(|p| p.x).sum::<f64>() / pts.len() as f64 - x_cloth;
        let expected = 0.5 * g * (theta.sin() - 0.7 * theta.cos()).max(0.0) * 0.25;
        eprintln!(
            "tan θ {tan}: block slid {:.2} mm, particles {:.2} mm (Coulomb: {:.2} mm)",
            block_slid * 1e3,
            cloth_slid * 1e3,
            expected * 1e3
        );
        if moves {
            assert!(block_slid > 0.5 * expected, "the Rapier body slides");
            assert!((cloth_slid - block_slid).abs() < 0.1 * block_slid);
        } else {
            assert!(block_slid.abs() < 1e-4 && cloth_slid.abs() < 1e-4);
        }
    }
}
