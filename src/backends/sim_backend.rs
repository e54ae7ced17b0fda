//! The Rapier simulator as a tick-loop backend: builds the script's scene, maps probes and events onto the simulator, and steps it once per tick.

use crate::backends::sim::fingers::FingerState;
use crate::backends::sim::{
    BarSpec, ClothSpec, Contactor as SimContactor, Disturbance, ObjectId as SimObject, PlateSpec,
    RigidSpec, ShapeSpec, SimConfig, SimWorld,
};
use crate::check::program::{Contactor, ForceComponent, ObjectKind, ProbeKind};
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::runtime::backend::{Backend, BackendFault};
use crate::runtime::sequencer::Event;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// A [`SimWorld`] driven by the tick loop.
pub struct SimBackend {
    world: SimWorld,
    /// Script object index → simulator object (None until it exists, or when not simulated).
    objects: Vec<Option<SimObject>>,
    /// Tip frame of each arm (grippers and pushes act there).
    tips: Vec<String>,
    /// Joint positions the simulation starts from, in the bound joint order.
    initial_q: Option<Vec<f64>>,
    /// For each bound joint, its index among the joints the simulator moves (`None`: a joint the
    /// simulator holds still, such as a gripper finger; it reads as 0 and takes no torque).
    map: Vec<Option<usize>>,
    sim_q: Vec<f64>,
    sim_qd: Vec<f64>,
    sim_tau: Vec<f64>,
    /// What the run noticed without stopping (a bar bolted at the wrong length).
    warnings: Vec<Diagnostic>,
    /// Each arm's parallel gripper, where its URDF has finger joints.
    fingers: Vec<Option<SimFingers>>,
    /// The `--input` values to play into the script's inputs.
    inputs: crate::runtime::input_plan::InputPlayer,
}

/// A parallel gripper of the simulated robot: its fingers' state, and the link and axis
/// (in that link's frame) they move along.
struct SimFingers {
    state: FingerState,
    parent: String,
    axis: nalgebra::Vector3<f64>,
}

/// How far (m) the hands may be from a bar's length when it bolts before a warning (the
/// checker's `imp::bar-misfit` uses the same).
pub use crate::rules::BAR_FIT_TOLERANCE;

/// The simulator settings `schedule` asks for: its control period, the robot block's armature
/// (none with `no_armature`), gravity on the robot's links when the script compensates it, and
/// `seed` for the cloth's jitter.
pub fn sim_config(schedule: &Schedule, seed: u64, no_armature: bool) -> SimConfig {
    SimConfig {
        dt: schedule.dt(),
        seed,
        armature: if no_armature {
            Vec::new()
        } else {
            schedule.robot.armature.clone()
        },
        robot_gravity: schedule.robot.compensate_gravity,
        self_collision: schedule.robot.self_collision,
        ..SimConfig::default()
    }
}

fn fault(e: crate::backends::sim::SimError) -> BackendFault {
    BackendFault::new(e.code(), e.to_string())
}

impl SimBackend {
    /// Loads the robot from `urdf` with `config` (its seed drives the cloth's jitter).
    pub fn new(urdf: &Path, config: SimConfig) -> Result<Self, Diagnostic> {
        let world = SimWorld::load(urdf, config).map_err(|e| e.to_diagnostic())?;
        Ok(Self::around(world))
    }

    /// Builds the simulator from the model a script was checked against, without reading its
    /// URDF again; `urdf` is the file the model came from (collision meshes resolve against it).
    pub fn from_model(model: &Model, urdf: &Path, config: SimConfig) -> Result<Self, Diagnostic> {
        let world =
            SimWorld::from_urdf(model.urdf(), urdf, config).map_err(|e| e.to_diagnostic())?;
        Ok(Self::around(world))
    }

    fn around(world: SimWorld) -> Self {
        SimBackend {
            world,
            objects: Vec::new(),
            tips: Vec::new(),
            initial_q: None,
            map: Vec::new(),
            sim_q: Vec::new(),
            sim_qd: Vec::new(),
            sim_tau: Vec::new(),
            warnings: Vec::new(),
            fingers: Vec::new(),
            inputs: Default::default(),
        }
    }

    /// Plays these `--input` values into the script's inputs, each from its time on.
    pub fn with_inputs(mut self, samples: Vec<crate::check::program::InputSample>) -> Self {
        self.inputs = crate::runtime::input_plan::InputPlayer::new(samples);
        self
    }

    /// Moves every parallel gripper on by one step: a gripper whose fingers close on an
    /// object with the force reached takes hold of it.
    fn step_fingers(&mut self) -> Result<(), BackendFault> {
        let dt = self.world.dt();
        for (arm, f) in self.fingers.iter_mut().enumerate() {
            let (Some(f), Some(tip)) = (f.as_mut(), self.tips.get(arm)) else {
                continue;
            };
            if f.state.reached || f.state.grasped {
                continue;
            }
            let axis = self.world.frame_pose(&f.parent).map_err(fault)?.rotation * f.axis;
            let object = self.world.object_width_at(tip, &axis).map_err(fault)?;
            if f.state.step(dt, object) {
                self.world.set_gripper(tip, true).map_err(fault)?;
            }
        }
        Ok(())
    }

    /// Starts the robot at these joint positions (bound joint order) instead of all zeros.
    pub fn with_initial_q(mut self, q: Vec<f64>) -> Self {
        self.initial_q = Some(q);
        self
    }

    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    pub fn world_mut(&mut self) -> &mut SimWorld {
        &mut self.world
    }

    /// Sets the order of the q, q̇ and τ vectors to `joints` (the model's degrees of freedom)
    /// and the start state, without a scene. Joints the simulator holds still (such as
    /// hpp-baxter's fingers) read as zero and take no torque.
    pub fn bind_joints(&mut self, joints: &[String]) -> Result<(), Diagnostic> {
        let frozen = self.world.frozen_joints().to_vec();
        let moving: Vec<&String> = joints.iter().filter(|j| !frozen.contains(j)).collect();
        self.world
            .set_joint_order(&moving)
            .map_err(|e| e.to_diagnostic())?;
        let mut k = 0;
        self.map = joints
            .iter()
            .map(|j| {
                (!frozen.contains(j)).then(|| {
                    k += 1;
                    k - 1
                })
            })
            .collect();
        self.sim_q = vec![0.0; moving.len()];
        self.sim_qd = vec![0.0; moving.len()];
        self.sim_tau = vec![0.0; moving.len()];
        if let Some(q) = &self.initial_q {
            for (i, m) in self.map.iter().enumerate() {
                if let (Some(m), Some(v)) = (m, q.get(i)) {
                    self.sim_q[*m] = *v;
                }
            }
            let qd = vec![0.0; self.sim_q.len()];
            self.world
                .set_state(&self.sim_q, &qd)
                .map_err(|e| e.to_diagnostic())?;
        }
        Ok(())
    }

    /// The simulator side of one end of a `contact_force`.
    fn contactor(&self, c: &Contactor) -> Option<SimContactor> {
        match c {
            Contactor::Object(o) => self.object(o.0).map(SimContactor::Object),
            Contactor::Link(l) => Some(SimContactor::Link(l.clone())),
        }
    }

    /// Says where a `contact_force` names a robot link that is one rigid body with other
    /// links that have collision shapes (fixed joints, frozen fingers): the probe reads the
    /// contacts of all of them (`imp::sim::merged-link`, a run warning).
    fn warn_merged_links(&mut self, schedule: &Schedule) {
        for p in &schedule.probes {
            let ProbeKind::ContactForce { a, b, .. } = &p.kind else {
                continue;
            };
            for c in [a, b] {
                let Contactor::Link(link) = c else { continue };
                let Ok(others) = self.world.links_sharing_body(link) else {
                    continue;
                };
                if others.is_empty() {
                    continue;
                }
                let names = others
                    .iter()
                    .map(|l| format!("`{l}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let d = Diagnostic::warning(
                    "imp::sim::merged-link",
                    format!(
                        "probe `{}`: in the simulator link `{link}` is one rigid body with {names} (fixed or frozen joints), so it reads their contacts too",
                        p.name.node
                    ),
                )
                .with_help("the simulator cannot tell these links' contacts apart: read the probe as the force on all of them")
                .with_label(p.span, "")
                .with_source(schedule.source.clone());
                self.warnings.push(d);
            }
        }
    }

    /// The simulator object of script object `index`, if it is in the scene.
    pub fn object(&self, index: usize) -> Option<SimObject> {
        self.objects.get(index).copied().flatten()
    }

    fn build_scene(&mut self, schedule: &Schedule) -> Result<(), Diagnostic> {
        let src = schedule.source.clone();
        let at = |span: crate::span::Span, d: Diagnostic| {
            d.with_label(span, "").with_source(src.clone())
        };
        self.objects = vec![None; schedule.objects.len()];
        // Rigid objects first: a shoe may stand on a table.
        for (i, obj) in schedule.objects.iter().enumerate() {
            let id = match solid_spec(schedule, obj) {
                Some(Solid::Rigid(spec)) => self.world.add_rigid(&spec),
                Some(Solid::Plate(spec)) => self.world.add_plate(&spec),
                None => continue,
            }
            .map_err(|e| at(obj.span, e.to_diagnostic()))?;
            self.objects[i] = Some(id);
            if !obj.robot_contact {
                self.world
                    .set_robot_contact(id, false)
                    .map_err(|e| at(obj.span, e.to_diagnostic()))?;
            }
        }
        for (i, obj) in schedule.objects.iter().enumerate() {
            match &obj.kind {
                ObjectKind::Cloth {
                    position,
                    size,
                    grid,
                    mass,
                } => {
                    let (w, d) = (size[0], size[1]);
                    let (nu, nv) = (grid[0].max(2), grid[1].max(2));
                    let mut spec = ClothSpec {
                        name: obj.name.node.clone(),
                        ..ClothSpec::default()
                    };
                    spec.num_u = nu;
                    spec.num_v = nv;
                    spec.spacing = [w / (nu - 1) as f64, d / (nv - 1) as f64];
                    spec.mass = *mass;
                    // Cloth u runs along world +y, cloth v along world −x (a +90° turn about z),
                    // so the corner particle sits at (x + d/2, y − w/2).
                    spec.pose = Isometry3::from_parts(
                        Translation3::new(
                            position.x + d / 2.0,
                            position.y - w / 2.0,
                            position.z + spec.particle_radius + 1e-3,
                        ),
                        UnitQuaternion::from_axis_angle(
                            &Vector3::z_axis(),
                            std::f64::consts::FRAC_PI_2,
                        ),
                    );
                    let id = self
                        .world
                        .add_cloth(&spec)
                        .map_err(|e| at(obj.span, e.to_diagnostic()))?;
                    self.objects[i] = Some(id);
                }
                // A bar bolted from a later phase joins the scene then.
                ObjectKind::Bar {
                    attach_phase: Some(p),
                    ..
                } if *p > 0 => {}
                ObjectKind::Bar { .. } => {
                    let id = self.add_bar(schedule, i)?;
                    self.objects[i] = Some(id);
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn add_bar(&mut self, schedule: &Schedule, i: usize) -> Result<SimObject, Diagnostic> {
        let src = schedule.source.clone();
        let obj = &schedule.objects[i];
        let at = |d: Diagnostic| d.with_label(obj.span, "").with_source(src.clone());
        let ObjectKind::Bar { between, mass, .. } = &obj.kind else {
            return Err(at(Diagnostic::error(
                "imp::sim::not-a-bar",
                "only a bar can be bolted on during a run",
            )));
        };
        let tip = |a: usize| schedule.arms.get(a).map(|p| p.tip.clone());
        let (Some(a), Some(b)) = (tip(between[0].0), tip(between[1].0)) else {
            return Err(at(Diagnostic::error(
                "imp::sim::bad-bar",
                "the bar joins arms the robot does not have",
            )));
        };
        let spec = BarSpec {
            name: obj.name.node.clone(),
            frame_a: a,
            frame_b: b,
            mass: *mass,
            ..BarSpec::default()
        };
        let id = self
            .world
            .add_bar(&spec)
            .map_err(|e| at(e.to_diagnostic()))?;
        // The bar bolts the hands where they are: say so when that is not the bar's length.
        if let (ObjectKind::Bar { length, .. }, Ok(gap)) = (&obj.kind, self.world.bar_length(id))
            && (gap - length).abs() > BAR_FIT_TOLERANCE
        {
            let d = Diagnostic::warning(
                "imp::sim::bar-misfit",
                format!(
                    "bar `{}` bolted at t = {:.3} s with the hands {:.1} cm apart, but it is {:.1} cm long",
                    obj.name.node,
                    self.world.time(),
                    gap * 100.0,
                    length * 100.0
                ),
            )
            .with_help("bring the hands to the bar's length before the phase that bolts it (`from PHASE`)");
            self.warnings.push(at(d));
        }
        Ok(id)
    }
}

/// A rigid scene object, as the simulator builds it.
enum Solid {
    Rigid(RigidSpec),
    Plate(PlateSpec),
}

/// The simulator's spec of a rigid scene object (`None` for cloth and bars, built apart).
fn solid_spec(schedule: &Schedule, obj: &crate::check::program::SceneObject) -> Option<Solid> {
    let name = obj.name.node.clone();
    match &obj.kind {
        ObjectKind::Table { position, size } => Some(Solid::Rigid(RigidSpec {
            name,
            shape: ShapeSpec::Box {
                half_extents: [size.x / 2.0, size.y / 2.0, size.z / 2.0],
            },
            pose: Isometry3::translation(position.x, position.y, position.z),
            mass: None,
            friction: 0.8,
        })),
        ObjectKind::Shoe {
            on,
            position,
            length,
            width,
            height,
        } => {
            let floor = on
                .and_then(|t| schedule.objects.get(t.0))
                .and_then(|t| match &t.kind {
                    ObjectKind::Table { position, size } => Some(position.z + size.z / 2.0),
                    _ => None,
                })
                .unwrap_or(position.z);
            Some(Solid::Rigid(RigidSpec {
                name,
                shape: ShapeSpec::Box {
                    half_extents: [length / 2.0, width / 2.0, height / 2.0],
                },
                pose: Isometry3::translation(position.x, position.y, floor + height / 2.0),
                mass: Some(0.6),
                friction: 0.8,
            }))
        }
        ObjectKind::Box {
            position,
            size,
            mass,
            friction,
        } => Some(Solid::Rigid(RigidSpec {
            name,
            shape: ShapeSpec::Box {
                half_extents: [size.x / 2.0, size.y / 2.0, size.z / 2.0],
            },
            pose: Isometry3::translation(position.x, position.y, position.z),
            mass: *mass,
            friction: *friction,
        })),
        ObjectKind::Cylinder {
            position,
            radius,
            height,
            mass,
            friction,
        } => Some(Solid::Rigid(RigidSpec {
            friction: *friction,
            ..RigidSpec::cylinder(&name, (*position).into(), *radius, *height, *mass)
        })),
        ObjectKind::Peg {
            position,
            radius,
            length,
            chamfer,
            mass,
            friction,
        } => Some(Solid::Rigid(RigidSpec {
            friction: *friction,
            ..RigidSpec::peg(&name, (*position).into(), *radius, *length, *chamfer, *mass)
        })),
        ObjectKind::Plate {
            position,
            size,
            hole,
            radius,
            friction,
        } => Some(Solid::Plate(PlateSpec {
            name,
            centre: (*position).into(),
            size: (*size).into(),
            hole: *hole,
            hole_radius: *radius,
            friction: *friction,
        })),
        _ => None,
    }
}

impl Backend for SimBackend {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn bind(&mut self, joints: &[String], schedule: &Schedule) -> Result<(), Diagnostic> {
        // The script's `start` configurations, unless the caller gave its own start.
        if self.initial_q.is_none() {
            self.initial_q = schedule.robot.start_q.clone();
        }
        self.bind_joints(joints)?;
        self.tips = schedule.arms.iter().map(|a| a.tip.clone()).collect();
        self.fingers = schedule
            .grippers
            .iter()
            .map(|g| {
                g.as_ref().map(|g| SimFingers {
                    state: FingerState::at(g.rest_width),
                    parent: g.parent.clone(),
                    axis: g.fingers.first().map_or(nalgebra::Vector3::y(), |f| f.axis),
                })
            })
            .collect();
        // A force/torque sensor at every arm's tip, for `tip_force` and force feedback.
        for tip in &self.tips {
            self.world
                .add_ft_sensor(tip)
                .map_err(|e| e.to_diagnostic())?;
        }
        self.build_scene(schedule)?;
        self.warn_merged_links(schedule);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.world.time()
    }

    fn read_state(&mut self, q: &mut [f64], qd: &mut [f64]) -> Result<(), BackendFault> {
        self.world
            .read_state(&mut self.sim_q, &mut self.sim_qd)
            .map_err(fault)?;
        for (i, m) in self.map.iter().enumerate() {
            let (vq, vqd) = m.map_or((0.0, 0.0), |m| (self.sim_q[m], self.sim_qd[m]));
            if let (Some(a), Some(b)) = (q.get_mut(i), qd.get_mut(i)) {
                (*a, *b) = (vq, vqd);
            }
        }
        Ok(())
    }

    fn calc_probes(&mut self, schedule: &Schedule, out: &mut [f64]) {
        for (i, p) in schedule.probes.iter().enumerate() {
            let v = match &p.kind {
                ProbeKind::ContactForce { a, b, component } => {
                    match (self.contactor(a), self.contactor(b)) {
                        (Some(ia), Some(ib)) => match self.world.contact_force(&ia, &ib) {
                            Ok(c) => match component {
                                ForceComponent::Normal => c.normal,
                                ForceComponent::Tangential => (c.force.norm_squared()
                                    - c.normal * c.normal)
                                    .max(0.0)
                                    .sqrt(),
                                other => other.of(&c.force),
                            },
                            Err(_) => f64::NAN,
                        },
                        // A removed object touches nothing.
                        _ => 0.0,
                    }
                }
                ProbeKind::ClothTension { .. } => match (self.tips.first(), self.tips.get(1)) {
                    (Some(a), Some(b)) => self.world.cloth_tension(a, b).unwrap_or(f64::NAN),
                    _ => f64::NAN,
                },
                ProbeKind::TipForce { arm, component } => match self.tips.get(arm.0) {
                    Some(tip) => self
                        .world
                        .tip_wrench(tip)
                        .map_or(f64::NAN, |w| component.of(&w.force)),
                    None => f64::NAN,
                },
                ProbeKind::TipTorque { arm, component } => match self.tips.get(arm.0) {
                    Some(tip) => self
                        .world
                        .tip_wrench(tip)
                        .map_or(f64::NAN, |w| component.of(&w.torque)),
                    None => f64::NAN,
                },
                ProbeKind::GripperWidth { arm } => match self.fingers.get(arm.0) {
                    Some(Some(f)) => f.state.width,
                    _ => f64::NAN,
                },
                ProbeKind::Grasped { arm } => match self.fingers.get(arm.0) {
                    Some(Some(f)) => f64::from(u8::from(f.state.grasped)),
                    _ => f64::NAN,
                },
                // The simulated fingers carry out every command.
                ProbeKind::GripFailed { arm } => match self.fingers.get(arm.0) {
                    Some(Some(_)) => 0.0,
                    _ => f64::NAN,
                },
                ProbeKind::GripForce { arm, component } => match self.tips.get(arm.0) {
                    Some(tip) => self
                        .world
                        .grip_force_vector(tip)
                        .map_or(f64::NAN, |f| component.of(&f)),
                    None => f64::NAN,
                },
                _ => continue,
            };
            if let Some(o) = out.get_mut(i) {
                *o = v;
            }
        }
    }

    fn read_tip_wrench(&mut self, arm: usize, out: &mut [f64; 6]) -> Result<bool, BackendFault> {
        let Some(tip) = self.tips.get(arm) else {
            return Ok(false);
        };
        let w = self.world.tip_wrench(tip).map_err(fault)?;
        out[..3].copy_from_slice(w.force.as_slice());
        out[3..].copy_from_slice(w.torque.as_slice());
        Ok(true)
    }

    fn warnings(&self) -> Vec<Diagnostic> {
        let mut all = self.world.load_warnings().to_vec();
        all.extend(self.warnings.iter().cloned());
        all
    }

    fn apply(&mut self, schedule: &Schedule, event: &Event) -> Result<(), BackendFault> {
        let tip = |a: usize| {
            self.tips.get(a).cloned().ok_or_else(|| {
                BackendFault::new("imp::sim::unknown-arm", format!("arm {a} does not exist"))
            })
        };
        match event {
            Event::Grip { arm, close } => {
                let t = tip(*arm)?;
                self.world
                    .set_gripper(&t, *close)
                    .map(|_| ())
                    .map_err(fault)
            }
            Event::GripWidth { arm, command } => {
                let t = tip(*arm)?;
                let Some(Some(f)) = self.fingers.get_mut(*arm) else {
                    return Err(BackendFault::new(
                        "imp::no-fingers",
                        format!("arm {arm}'s URDF has no finger joints to drive to a width"),
                    ));
                };
                // Opening lets go of what the fingers held.
                let opens = command.width > f.state.width;
                f.state.command(command.width, command.speed, command.force);
                if opens {
                    self.world.set_gripper(&t, false).map_err(fault)?;
                }
                Ok(())
            }
            Event::Push {
                arm,
                force,
                duration,
            } => {
                let t = tip(*arm)?;
                self.world
                    .disturb(&Disturbance::Push {
                        frame: t,
                        force: [force.x, force.y, force.z],
                        duration: *duration,
                    })
                    .map_err(fault)
            }
            Event::Release { arm, .. } => {
                let t = tip(*arm)?;
                self.world
                    .disturb(&Disturbance::Release { gripper: t })
                    .map_err(fault)
            }
            Event::Attach { object } => {
                let id = self
                    .add_bar(schedule, *object)
                    .map_err(|d| BackendFault::new("imp::sim::attach", d.message))?;
                if let Some(slot) = self.objects.get_mut(*object) {
                    *slot = Some(id);
                }
                Ok(())
            }
            Event::RemoveObject { object } => {
                let Some(id) = self.object(*object) else {
                    return Ok(());
                };
                self.world.remove_object(id).map_err(fault)?;
                if let Some(slot) = self.objects.get_mut(*object) {
                    *slot = None;
                }
                Ok(())
            }
        }
    }

    fn write_torques(&mut self, tau: &[f64]) -> Result<(), BackendFault> {
        for (i, m) in self.map.iter().enumerate() {
            if let (Some(m), Some(t)) = (m, tau.get(i)) {
                self.sim_tau[*m] = *t;
            }
        }
        self.world.set_torques(&self.sim_tau).map_err(fault)
    }

    fn read_inputs(
        &mut self,
        _schedule: &Schedule,
        t: f64,
        slots: &mut [crate::runtime::sequencer::InputSlot],
    ) -> Result<(), BackendFault> {
        self.inputs.play(t, slots);
        Ok(())
    }

    fn advance(&mut self) -> Result<(), BackendFault> {
        self.step_fingers()?;
        self.world.step().map_err(fault)
    }
}
