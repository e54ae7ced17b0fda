//! Contact and force sensing in the simulator (issue 12): robot links collide through their URDF collision geometry, the force/torque sensor at a tip, contact forces for any pair, loose pegs and plates with holes, bar release, bad collision meshes and determinism, each against a closed-form number.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::backends::sim::{
    BarSpec, Contactor, Disturbance, ObjectId, PlateSpec, RigidSpec, SimConfig, SimWorld,
};
use imp::model::{Data, Model, ReferenceFrame, calc_forward_kinematics, calc_frame_jacobian};
use nalgebra::{DMatrix, Rotation3, Vector3};

const G: f64 = 9.81;
/// Panda "ready" pose: well away from singularities, hand pointing down.
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
const TCP: &str = "panda_hand_tcp";

fn panda_config() -> SimConfig {
    SimConfig::default().without_armature()
}

/// A Panda in the simulator with its kinematic model, for joint and Cartesian control.
struct Panda {
    sim: SimWorld,
    model: Model,
    data: Data,
    /// Model DOF of each simulator joint.
    dofs: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    q_model: Vec<f64>,
    jac: DMatrix<f64>,
    tau: Vec<f64>,
}

impl Panda {
    fn new(config: SimConfig) -> Panda {
        let urdf = robots::panda_urdf();
        let mut sim = SimWorld::load(&urdf, config).unwrap();
        let names: Vec<String> = (1..=7).map(|k| format!("panda_joint{k}")).collect();
        sim.set_joint_order(&names).unwrap();
        sim.set_state(&READY, &[0.0; 7]).unwrap();
        let model = Model::from_urdf_file(&urdf).unwrap();
        let dofs = names.iter().map(|n| model.dof_index(n).unwrap()).collect();
        let data = Data::new(&model);
        let nd = model.num_dofs();
        Panda {
            sim,
            data,
            dofs,
            q: vec![0.0; 7],
            qd: vec![0.0; 7],
            q_model: vec![0.0; nd],
            jac: DMatrix::zeros(6, nd),
            tau: vec![0.0; 7],
            model,
        }
    }

    fn read(&mut self) {
        self.sim.read_state(&mut self.q, &mut self.qd).unwrap();
    }

    /// One step of a joint PD hold around `target`.
    fn step_joint_pd(&mut self, target: &[f64; 7]) {
        self.read();
        for (k, t) in target.iter().enumerate() {
            self.tau[k] = 60.0 * (t - self.q[k]) - 6.0 * self.qd[k];
        }
        self.sim.set_torques(&self.tau).unwrap();
        self.sim.step().unwrap();
    }

    /// One step of a Cartesian spring-damper at the TCP towards `x_ref` (position) and `r_ref`
    /// (orientation): τ = Jᵀ [K (x_ref − x) − D ẋ; K_r e_r − D_r ω] − d q̇.
    fn step_cartesian(&mut self, x_ref: Vector3<f64>, r_ref: &Rotation3<f64>, k: f64) {
        self.read();
        for (i, &d) in self.dofs.iter().enumerate() {
            self.q_model[d] = self.q[i];
        }
        calc_forward_kinematics(&self.model, &mut self.data, &self.q_model);
        let frame = self.model.find_frame(TCP).unwrap();
        calc_frame_jacobian(
            &self.model,
            &self.data,
            frame,
            ReferenceFrame::LocalWorldAligned,
            &mut self.jac,
        );
        let pose = self.sim.frame_pose(TCP).unwrap();
        let x = pose.translation.vector;
        let r = pose.rotation.to_rotation_matrix();
        let mut v = Vector3::zeros();
        let mut w = Vector3::zeros();
        for (i, &d) in self.dofs.iter().enumerate() {
            for a in 0..3 {
                v[a] += self.jac[(a, d)] * self.qd[i];
                w[a] += self.jac[(a + 3, d)] * self.qd[i];
            }
        }
        let damping = 2.0 * (k * 3.0).sqrt();
        let f = (x_ref - x) * k - v * damping;
        let e_r = (r_ref * r.transpose()).scaled_axis();
        let m = e_r * 60.0 - w * 6.0;
        for (i, &d) in self.dofs.iter().enumerate() {
            let mut t = -0.5 * self.qd[i];
            for a in 0..3 {
                t += self.jac[(a, d)] * f[a] + self.jac[(a + 3, d)] * m[a];
            }
            self.tau[i] = t;
        }
        self.sim.set_torques(&self.tau).unwrap();
        self.sim.step().unwrap();
    }
}

fn run(p: &mut Panda, seconds: f64, target: &[f64; 7]) {
    for _ in 0..(seconds / p.sim.dt()).round() as usize {
        p.step_joint_pd(target);
    }
}

fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

#[test]
fn issue_12_box_on_table_reads_its_weight() {
    let mut p = Panda::new(panda_config());
    let m = 2.0;
    let table = p
        .sim
        .add_rigid(&RigidSpec::table([1.5, 0.0, 0.3], [0.3, 0.3, 0.02]))
        .unwrap();
    let size = [0.1, 0.08, 0.06];
    let b = p
        .sim
        .add_rigid(&RigidSpec::cuboid(
            "box",
            [1.5, 0.0, 0.3 + size[2] / 2.0],
            size,
            Some(m),
        ))
        .unwrap();
    run(&mut p, 1.0, &READY);
    let c = p
        .sim
        .contact_force(&Contactor::Object(b), &Contactor::Object(table))
        .unwrap();
    eprintln!(
        "box on table: normal {:.3} N, force {:?}",
        c.normal, c.force
    );
    assert!(
        rel_err(c.normal, m * G) < 0.02,
        "normal {} vs m·g {}",
        c.normal,
        m * G
    );
    // The table pushes the box up.
    assert!(rel_err(c.force.z, m * G) < 0.02, "force z {}", c.force.z);
    assert!(c.force.xy().norm() < 0.02 * m * G);
    assert_eq!(p.sim.contact_normal_force(b, table).unwrap(), c.normal);
    // The other way round, the box pushes the table down.
    let back = p
        .sim
        .contact_force(&Contactor::Object(table), &Contactor::Object(b))
        .unwrap();
    assert!((back.force + c.force).norm() < 1e-9);
}

#[test]
fn issue_12_push_on_free_panda_tip_reads_the_push() {
    let mut p = Panda::new(panda_config());
    p.sim.add_ft_sensor(TCP).unwrap();
    p.sim.add_ft_sensor("panda_link5").unwrap();
    run(&mut p, 0.1, &READY);
    let before = p.sim.tip_wrench(TCP).unwrap();
    assert!(
        before.force.norm() < 1e-6,
        "no contact, no push: {before:?}"
    );
    let f = Vector3::new(3.0, -4.0, 12.0);
    p.sim
        .disturb(&Disturbance::Push {
            frame: TCP.into(),
            force: f.into(),
            duration: 1.0,
        })
        .unwrap();
    run(&mut p, 0.5, &READY);
    let w = p.sim.tip_wrench(TCP).unwrap();
    eprintln!("push {f:?}: tip_wrench {:?} / {:?}", w.force, w.torque);
    assert!(
        (w.force - f).norm() / f.norm() < 0.05,
        "{:?} vs {f:?}",
        w.force
    );
    // Pushed at the sensor's own origin: no torque about it.
    assert!(w.torque.norm() < 0.01 * f.norm(), "{:?}", w.torque);
    // A sensor further up the arm reads the same force with its lever arm.
    let w5 = p.sim.tip_wrench("panda_link5").unwrap();
    let arm = p.sim.frame_pose(TCP).unwrap().translation.vector
        - p.sim.frame_pose("panda_link5").unwrap().translation.vector;
    let torque = arm.cross(&f);
    eprintln!("at panda_link5: {:?} vs r × F = {torque:?}", w5.torque);
    assert!((w5.force - f).norm() / f.norm() < 0.05);
    assert!((w5.torque - torque).norm() / torque.norm() < 0.05);
    // The push ends: the reading decays to zero.
    run(&mut p, 0.6, &READY);
    assert!(p.sim.tip_wrench(TCP).unwrap().force.norm() < 0.05);
}

/// The Panda's hand driven down onto a table by a Cartesian spring of stiffness `k` whose
/// reference ends `depth` below the table top. Returns (TCP z at first touch, final TCP z,
/// final reference z, the sim).
fn press(k: f64, depth: f64) -> (f64, f64, f64, Panda) {
    let mut p = Panda::new(panda_config());
    p.sim.add_ft_sensor(TCP).unwrap();
    let start = p.sim.frame_pose(TCP).unwrap();
    let x0 = start.translation.vector;
    let r0 = start.rotation.to_rotation_matrix();
    // The table top 5 cm below the TCP at the start, small enough to stay clear of the
    // shoulder (a wider one touches panda_link2, which the TCP sensor does not see).
    let top = x0.z - 0.05;
    p.sim
        .add_rigid(&RigidSpec::table([x0.x, x0.y, top], [0.12, 0.12, 0.02]))
        .unwrap();
    let end = top - depth;
    let mut touch = None;
    let steps = 2500;
    let mut z_ref = x0.z;
    for n in 0..steps {
        let t = n as f64 * p.sim.dt();
        z_ref = (x0.z - 0.1 * t).max(end);
        p.step_cartesian(Vector3::new(x0.x, x0.y, z_ref), &r0, k);
        let z = p.sim.frame_pose(TCP).unwrap().translation.z;
        if touch.is_none() && p.sim.tip_wrench_raw(TCP).unwrap().force.z > 0.0 {
            touch = Some(z);
        }
    }
    let z = p.sim.frame_pose(TCP).unwrap().translation.z;
    (touch.expect("the hand touched the table"), z, z_ref, p)
}

#[test]
fn issue_12_table_stops_the_panda_hand_and_the_sensor_reads_the_press() {
    for (k, depth) in [(1000.0, 0.02), (3000.0, 0.01)] {
        let (touch, z, z_ref, p) = press(k, depth);
        let w = p.sim.tip_wrench(TCP).unwrap();
        // Static balance: the table holds the spring, K (z − z_ref).
        let spring = k * (z - z_ref);
        let penetration = touch - z;
        eprintln!(
            "K = {k} N/m, d = {depth} m: touch z {touch:.4}, final z {z:.4}, penetration \
             {:.2} mm, sensor z {:.2} N, spring {spring:.2} N, K·d = {:.2} N",
            penetration * 1e3,
            w.force.z,
            k * depth
        );
        assert!(penetration < 0.01, "penetration {penetration}");
        assert!(spring > 0.5 * k * depth, "the spring is loaded: {spring}");
        assert!(
            rel_err(w.force.z, spring) < 0.10,
            "{} vs {spring}",
            w.force.z
        );
        // The table pushes up on the hand; contact_force names the link and reads the same.
        let table = p.sim.object_id("table").unwrap();
        let c = p
            .sim
            .contact_force(
                &Contactor::Link("panda_hand".into()),
                &Contactor::Object(table),
            )
            .unwrap();
        assert!(rel_err(c.force.z, spring) < 0.10, "contact {:?}", c.force);
        assert!(c.normal > 0.0);
        // Only the hand touches the table (links 0-6 do not).
        for l in 0..7 {
            let link = Contactor::Link(format!("panda_link{l}"));
            let c = p
                .sim
                .contact_force(&link, &Contactor::Object(table))
                .unwrap();
            assert_eq!(c.normal, 0.0, "panda_link{l} touches the table");
        }
    }
}

#[test]
fn issue_12_robot_contact_off_lets_the_hand_through_the_table() {
    let mut p = Panda::new(panda_config());
    let start = p.sim.frame_pose(TCP).unwrap();
    let x0 = start.translation.vector;
    let r0 = start.rotation.to_rotation_matrix();
    let top = x0.z - 0.05;
    let table = p
        .sim
        .add_rigid(&RigidSpec::table([x0.x, x0.y, top], [0.12, 0.12, 0.02]))
        .unwrap();
    p.sim.set_robot_contact(table, false).unwrap();
    for _ in 0..1500 {
        p.step_cartesian(Vector3::new(x0.x, x0.y, top - 0.02), &r0, 1000.0);
    }
    let z = p.sim.frame_pose(TCP).unwrap().translation.z;
    eprintln!("robot contact off: TCP at {z:.4}, table top {top:.4}");
    assert!(z < top - 0.015, "the hand passed through: {z}");
    // A box still rests on it.
    let b = p
        .sim
        .add_rigid(&RigidSpec::cuboid(
            "box",
            [x0.x + 0.08, x0.y, top + 0.03],
            [0.04, 0.04, 0.04],
            Some(0.5),
        ))
        .unwrap();
    run(&mut p, 0.5, &READY);
    let zb = p.sim.object_pose(b).unwrap().translation.z;
    assert!((zb - (top + 0.02)).abs() < 0.002, "box at {zb}");
}

#[test]
fn issue_12_contact_runs_are_deterministic() {
    let a = press(1000.0, 0.02).3.sim.state_hash();
    let b = press(1000.0, 0.02).3.sim.state_hash();
    assert_eq!(a, b);
}

fn peg(name: &str, centre: [f64; 3]) -> RigidSpec {
    RigidSpec::cylinder(name, centre, 0.008, 0.06, Some(0.1))
}

#[test]
fn issue_12_held_peg_moves_with_the_hand_and_falls_when_released() {
    let mut p = Panda::new(panda_config());
    p.sim.add_ft_sensor(TCP).unwrap();
    let tcp = p.sim.frame_pose(TCP).unwrap().translation.vector;
    // Just below the fingertips (the Panda's prismatic fingers are frozen closed, so a peg
    // between them would overlap their collision hulls once released), top 5 mm under the TCP.
    let id = p
        .sim
        .add_rigid(&peg("peg", [tcp.x, tcp.y, tcp.z - 0.035]))
        .unwrap();
    assert_eq!(p.sim.set_gripper(TCP, true).unwrap(), 1);
    assert_eq!(p.sim.held_objects(TCP).unwrap(), vec![id]);
    let offset =
        |p: &Panda| p.sim.frame_pose(TCP).unwrap().inverse() * p.sim.object_pose(id).unwrap();
    let held_at = offset(&p);
    run(&mut p, 0.3, &READY);
    // Hanging still: the grip carries the peg's weight and the sensor reads it pulling down.
    let grip = p.sim.grip_force_vector(TCP).unwrap();
    let w = p.sim.tip_wrench(TCP).unwrap();
    eprintln!("held peg: grip {grip:?}, sensor {:?}", w.force);
    assert!(rel_err(grip.z, 0.1 * G) < 0.05, "grip {grip:?}");
    assert!(rel_err(-w.force.z, 0.1 * G) < 0.05, "sensor {:?}", w.force);
    // Swing the arm: the peg stays in the hand.
    let mut moved = READY;
    moved[0] += 0.4;
    moved[3] += 0.2;
    run(&mut p, 2.0, &moved);
    let travel = (p.sim.frame_pose(TCP).unwrap().translation.vector - tcp).norm();
    let slip = (offset(&p).translation.vector - held_at.translation.vector).norm();
    eprintln!("hand moved {travel:.3} m, peg slipped {:.2} mm", slip * 1e3);
    assert!(travel > 0.1);
    assert!(slip < 1e-3);
    // Released, it falls freely: ½ g t² in 0.2 s.
    let z0 = p.sim.object_pose(id).unwrap().translation.z;
    p.sim
        .disturb(&Disturbance::Release {
            gripper: TCP.into(),
        })
        .unwrap();
    run(&mut p, 0.2, &moved);
    let drop = z0 - p.sim.object_pose(id).unwrap().translation.z;
    eprintln!(
        "released peg fell {drop:.4} m (½ g t² = {:.4})",
        0.5 * G * 0.04
    );
    assert!(rel_err(drop, 0.5 * G * 0.2 * 0.2) < 0.05);
    assert!(p.sim.grip_force(TCP).unwrap() == 0.0);
}

fn plate_scene() -> (Panda, ObjectId) {
    let mut p = Panda::new(panda_config());
    let plate = p
        .sim
        .add_plate(&PlateSpec {
            name: "plate".into(),
            centre: [1.5, 0.0, 0.3],
            size: [0.2, 0.2, 0.01],
            hole: [0.03, 0.0],
            hole_radius: 0.012,
            friction: 0.8,
        })
        .unwrap();
    (p, plate)
}

#[test]
fn issue_12_peg_drops_through_the_hole_and_rests_beside_it() {
    let (mut p, plate) = plate_scene();
    let over_hole = p.sim.add_rigid(&peg("in", [1.53, 0.0, 0.36])).unwrap();
    let beside = p.sim.add_rigid(&peg("out", [1.45, 0.05, 0.36])).unwrap();
    run(&mut p, 1.0, &READY);
    let z_in = p.sim.object_pose(over_hole).unwrap().translation.z;
    let z_out = p.sim.object_pose(beside).unwrap().translation.z;
    let top = 0.305;
    eprintln!("peg over the hole at z {z_in:.3}, peg beside it at z {z_out:.4}");
    // Through the plate: its top (centre + 3 cm) is below the plate's bottom.
    assert!(z_in + 0.03 < 0.295, "peg over the hole stuck at {z_in}");
    // Beside the hole it stands on the plate, its weight on it.
    assert!(
        (z_out - 0.03 - top).abs() < 0.002,
        "peg beside the hole at {z_out}"
    );
    let c = p
        .sim
        .contact_force(&Contactor::Object(beside), &Contactor::Object(plate))
        .unwrap();
    assert!(rel_err(c.normal, 0.1 * G) < 0.05, "{c:?}");
}

/// The deepest point (m below the plate's top) the chamfered peg held by the Panda reaches when
/// its hand is lowered at 1 cm/s for 3.5 s, from 1 cm above a plate whose hole is on the peg's
/// axis, and the largest peg-on-plate normal force (N) on the way.
fn lower_held_peg_into_hole() -> (f64, f64) {
    let mut p = Panda::new(panda_config());
    let tcp = p.sim.frame_pose(TCP).unwrap().translation.vector;
    // A 10 mm peg, 8 cm long, chamfered 4 mm, its top 15 mm under the TCP, in a 13 mm hole.
    let (radius, length) = (0.01, 0.08);
    let centre = [tcp.x, tcp.y, tcp.z - 0.015 - length / 2.0];
    let spec = RigidSpec::peg("peg", centre, radius, length, 0.004, 0.1);
    let peg = p.sim.add_rigid(&spec).unwrap();
    assert_eq!(p.sim.set_gripper(TCP, true).unwrap(), 1);
    let top = centre[2] - length / 2.0 - 0.01;
    let plate = p
        .sim
        .add_plate(&PlateSpec {
            name: "plate".into(),
            centre: [tcp.x, tcp.y, top - 0.02],
            size: [0.2, 0.2, 0.04],
            hole: [0.0, 0.0],
            hole_radius: 0.013,
            friction: 0.3,
        })
        .unwrap();
    let down = p.sim.frame_pose(TCP).unwrap().rotation.to_rotation_matrix();
    let (mut deepest, mut worst) = (f64::NEG_INFINITY, 0.0f64);
    let steps = (3.5 / p.sim.dt()).round() as usize;
    for i in 0..steps {
        let z = tcp.z - 0.01 * i as f64 * p.sim.dt();
        p.step_cartesian(Vector3::new(tcp.x, tcp.y, z), &down, 1000.0);
        let bottom = p.sim.object_pose(peg).unwrap().translation.z - length / 2.0;
        deepest = deepest.max(top - bottom);
        let c = p
            .sim
            .contact_force(&Contactor::Object(peg), &Contactor::Object(plate))
            .unwrap();
        worst = worst.max(c.normal);
    }
    (deepest, worst)
}

#[test]
fn issue_12_held_peg_lowered_onto_the_hole_slides_in() {
    // The hand goes 25 mm below where the peg's tip meets the plate's top; the peg, 3 mm from
    // the hole's wall all round, follows it. With Rapier's contact recycling on the plate, the
    // tilted normals the rim gave the peg stayed frozen: it stopped 11 mm in, pressed up with
    // 16-140 N. What is left are a few N at most, from contacts Rapier's GJK reports 2-3 mm
    // deep where the peg is 3 mm clear (parry's `contact` disagrees with its `distance` there).
    let (depth, force) = lower_held_peg_into_hole();
    eprintln!(
        "held peg {:.1} mm into the hole, peg-plate force at most {force:.3} N",
        depth * 1e3
    );
    assert!(depth > 0.023, "the peg stopped {:.1} mm in", depth * 1e3);
    assert!(force < 5.0, "the peg pressed on the plate with {force} N");
}

#[test]
fn issue_12_bad_plate_is_refused() {
    let mut p = Panda::new(panda_config());
    let e = p
        .sim
        .add_plate(&PlateSpec {
            name: "plate".into(),
            centre: [1.5, 0.0, 0.3],
            size: [0.2, 0.2, 0.01],
            hole: [0.095, 0.0],
            hole_radius: 0.012,
            friction: 0.8,
        })
        .unwrap_err();
    assert_eq!(e.code(), "imp::sim::bad-config");
}

#[test]
fn issue_12_released_bar_falls() {
    let urdf = robots::baxter_urdf();
    let mut sim = SimWorld::load(&urdf, robots::baxter_sim_config()).unwrap();
    let q0: Vec<f64> = sim
        .joint_names()
        .iter()
        .map(|n| robots::baxter_nominal_angle(n).unwrap_or(0.0))
        .collect();
    let n = q0.len();
    sim.set_state(&q0, &vec![0.0; n]).unwrap();
    let spec: BarSpec = robots::bar_for(&urdf);
    let gap = sim.frame_distance(&spec.frame_a, &spec.frame_b).unwrap();
    let bar = sim.add_bar(&spec).unwrap();
    assert!((sim.bar_length(bar).unwrap() - gap).abs() < 1e-9);
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut hold = |sim: &mut SimWorld, steps: usize| {
        for _ in 0..steps {
            sim.read_state(&mut q, &mut qd).unwrap();
            for k in 0..n {
                tau[k] = 80.0 * (q0[k] - q[k]) - 8.0 * qd[k];
            }
            sim.set_torques(&tau).unwrap();
            sim.step().unwrap();
        }
    };
    hold(&mut sim, 200);
    let z0 = sim.object_pose(bar).unwrap().translation.z;
    assert!(sim.closure_error(bar).unwrap().0 < 1e-3, "bolted");
    sim.disturb(&Disturbance::Release {
        gripper: spec.frame_a.clone(),
    })
    .unwrap();
    hold(&mut sim, 300);
    let drop = z0 - sim.object_pose(bar).unwrap().translation.z;
    eprintln!("released bar fell {drop:.4} m in 0.3 s");
    assert!(rel_err(drop, 0.5 * G * 0.09) < 0.05, "drop {drop}");
    // Unbolting names bars only.
    let e = sim
        .disturb(&Disturbance::Unbolt {
            object: "nothing".into(),
        })
        .unwrap_err();
    assert_eq!(e.code(), "imp::sim::unknown-object");
}

#[test]
fn issue_12_unreadable_collision_mesh_warns_and_the_robot_loads() {
    let dir = std::env::temp_dir().join(format!("imp-bad-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("broken.stl"), "this is not a mesh").unwrap();
    let inertial = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;
    let urdf = format!(
        r#"<robot name="bad_mesh">
  <link name="base">{inertial}
    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <link name="arm">{inertial}
    <collision><geometry><mesh filename="package://imp_no_such_package/arm.stl"/></geometry></collision>
  </link>
  <link name="tool">{inertial}
    <collision><geometry><mesh filename="broken.stl"/></geometry></collision>
  </link>
  <link name="tip">{inertial}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="fixed_tool" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="0 0 0.2"/></joint>
  <joint name="j2" type="revolute"><parent link="tool"/><child link="tip"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>"#
    );
    let path = dir.join("bad_mesh.urdf");
    std::fs::write(&path, urdf).unwrap();
    let mut sim = SimWorld::load(&path, SimConfig::default().without_armature()).unwrap();
    let warnings = sim.load_warnings().to_vec();
    for w in &warnings {
        eprintln!("{}: {}", w.code, w.message);
    }
    assert_eq!(warnings.len(), 2);
    for (w, link) in warnings.iter().zip(["arm", "tool"]) {
        assert_eq!(w.code, "imp::collision-mesh-unreadable");
        assert!(w.message.contains(&path.display().to_string()));
        assert!(
            w.message.contains(&format!("link `{link}`")),
            "{}",
            w.message
        );
    }
    // It runs; the link with a box still collides: a box dropped on the base comes to rest on
    // its top (z = 0.05).
    let b = sim
        .add_rigid(&RigidSpec::cuboid(
            "box",
            [0.1, 0.0, 0.2],
            [0.04, 0.04, 0.04],
            Some(0.1),
        ))
        .unwrap();
    for _ in 0..500 {
        sim.step().unwrap();
    }
    let z = sim.object_pose(b).unwrap().translation.z;
    assert!((z - 0.07).abs() < 0.002, "box at {z}, base top at 0.05");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_12_example_robots_load_their_collision_meshes() {
    for urdf in [robots::panda_urdf(), robots::ur5_urdf()] {
        let sim = SimWorld::load(&urdf, panda_config()).unwrap();
        let w: Vec<&str> = sim
            .load_warnings()
            .iter()
            .map(|d| d.message.as_str())
            .collect();
        assert!(w.is_empty(), "{}: {w:?}", urdf.display());
    }
}

/// Folds the Panda's elbow (joint 4) towards its limit and returns the final angle and the
/// largest contact force between two of its links.
fn fold_elbow(self_collision: bool) -> (f64, f64) {
    let mut p = Panda::new(SimConfig {
        self_collision,
        ..panda_config()
    });
    let mut target = READY;
    target[1] = 1.2;
    target[3] = -3.0;
    target[5] = 3.5;
    run(&mut p, 1.5, &target);
    p.read();
    let mut worst: f64 = 0.0;
    for a in 0..8 {
        for b in (a + 1)..8 {
            let c = p
                .sim
                .contact_force(
                    &Contactor::Link(format!("panda_link{a}")),
                    &Contactor::Link(format!("panda_link{b}")),
                )
                .unwrap();
            worst = worst.max(c.normal);
        }
    }
    (p.q[3], worst)
}

#[test]
fn issue_12_self_collision_is_off_by_default_and_blocks_when_on() {
    let (q_off, f_off) = fold_elbow(false);
    let (q_on, f_on) = fold_elbow(true);
    eprintln!("fold: off q4 {q_off:.3} (link force {f_off:.2} N), on q4 {q_on:.3} ({f_on:.2} N)");
    assert_eq!(f_off, 0.0);
    assert!(f_on > 0.0, "the links touch with self-collision on");
    assert!((q_on - q_off).abs() > 0.01, "the contact stops the fold");
    // At the ready pose nothing touches, even with self-collision on (joined links never do).
    let mut p = Panda::new(SimConfig {
        self_collision: true,
        ..panda_config()
    });
    run(&mut p, 0.5, &READY);
    p.read();
    for (q, r) in p.q.iter().zip(READY) {
        assert!((q - r).abs() < 1e-3, "{:?}", p.q);
    }
}

/// A `contact_force` on a link that the simulator merged with other links that have collision
/// shapes (the Panda's fingers, frozen, on the hand and `panda_link7`) warns in the run, naming
/// them; a link alone on its body (`panda_link3`) does not.
#[test]
fn issue_12_contact_force_on_a_merged_link_warns_in_the_run() {
    use imp::runtime::run::{RunOptions, run};
    let script = r#"robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}
scene {
    table top { at [0.45, 0, 0.075] m  size [0.5, 0.8, 0.05] m }
}
element hold = joint(hand) { stiffness 10 Nm/rad  damping 1 Nms/rad  reference start }
probe fingers = contact_force(panda_leftfinger, top)
probe upper_arm = contact_force(panda_link3, top)
task t { phase p for 0.01 s { add hold } }
"#;
    let loaded = sim_task::load_text("merged.imp", script.to_string(), None);
    let mut backend = sim_task::sim_backend(&loaded, 0);
    let opts = RunOptions::default();
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    let merged: Vec<&String> = s
        .warnings
        .iter()
        .filter(|w| w.starts_with("imp::sim::merged-link"))
        .collect();
    assert_eq!(merged.len(), 1, "{:?}", s.warnings);
    let w = merged[0];
    assert!(w.contains("probe `fingers`"), "{w}");
    for other in ["`panda_hand`", "`panda_rightfinger`", "`panda_link7`"] {
        assert!(w.contains(other), "{other} not named: {w}");
    }
    assert!(!w.contains("upper_arm"), "{w}");
}
