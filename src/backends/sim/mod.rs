//! The Rapier simulator backend: a torque-driven URDF robot (Rapier multibodies, one per chain) with scene objects, a deformable cloth, grippers, disturbances and force probes. Knows nothing about scripts.
//!
//! All of the public API is f64, nalgebra and slices; Rapier's f32 glam types stay inside this
//! module. Joint values are exchanged in a caller-chosen joint order ([`SimWorld::set_joint_order`]).
//!
//! How it is built (findings of the trial in issue 4, checked by `tests/sim_*.rs`):
//! - The URDF is loaded with `rapier3d-urdf` as multibodies with fixed roots (self contacts
//!   only with [`SimConfig::self_collision`]). Links reached through fixed joints are merged
//!   into their parent first (mass, centre of mass and inertia combined), keeping every link
//!   name as a frame; each chain off the fixed root becomes its own multibody (arms and head),
//!   which leaves the dynamics unchanged and makes the step much cheaper.
//! - The links collide with scene objects through their `<collision>` shapes (`collide.rs`:
//!   meshes as convex hulls, an unreadable mesh is a [`SimWorld::load_warnings`] entry); cloth
//!   particles collide with scene objects only.
//! - Force probes (`contact.rs`): [`SimWorld::contact_force`] between any two objects or links,
//!   and force/torque sensors at robot frames ([`SimWorld::add_ft_sensor`],
//!   [`SimWorld::tip_wrench`]), which read the wrench the environment exerts on the robot.
//! - A joint torque is applied as equal and opposite torques about the joint axis on the child
//!   and parent bodies; forces are reset every step.
//! - Joint damping comes from `<dynamics damping>` (the loader ignores it), the thesis's
//!   reflected motor inertias (Eqn 4.6) a script gives are the multibody armature, robot
//!   bodies have gravity scale 0 (the robot cancels gravity itself) unless
//!   `SimConfig::robot_gravity` is set, while scene objects fall.
//! - The first-step accelerations match Pinocchio to the f32 limit (`tests/sim_dynamics.rs`).
//!
//! ```no_run
//! use imp::backends::sim::{SimConfig, SimWorld};
//! # fn main() -> Result<(), imp::backends::sim::SimError> {
//! let mut sim = SimWorld::load("baxter.urdf".as_ref(), SimConfig::default())?;
//! sim.set_joint_order(&["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"])?;
//! let (mut q, mut qd, mut tau) = ([0.0; 7], [0.0; 7], [0.0; 7]);
//! for _ in 0..1000 {
//!     sim.read_state(&mut q, &mut qd)?;
//!     for k in 0..7 {
//!         tau[k] = -20.0 * q[k] - 2.0 * qd[k];
//!     }
//!     sim.set_torques(&tau)?;
//!     sim.step()?;
//! }
//! let hand = sim.frame_pose("left_gripper")?;
//! # let _ = hand;
//! # Ok(())
//! # }
//! ```

mod cloth;
mod collide;
mod contact;
mod convert;
pub mod fingers;
mod gripper;
mod robot;
mod scene;

pub use cloth::{ClothSpec, LinkKind};
pub use collide::{LinkBounds, link_bounds};
pub use contact::{ContactForce, Contactor, Wrench};
pub use scene::{
    BarSpec, ObjectId, PlateSpec, RigidSpec, ShapeSpec, ShoeshineIds, ShoeshineLayout,
    shoeshine_scene,
};

use cloth::Cloth;
use contact::FtSensor;
use convert::{pose_to_na, vec_from_arr, vec_from_na};
use gripper::Gripper;
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::{PhysicsWorld, RigidBodyHandle};
use robot::LoadedRobot;
use scene::SceneObject;
use std::hash::{Hash, Hasher};
use std::path::Path;

/// What can go wrong in the simulator. Every variant has a stable code ([`SimError::code`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("cannot read `{path}`: {message}")]
    Io { path: String, message: String },
    #[error("invalid URDF: {0}")]
    BadUrdf(String),
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    #[error("joint `{0}` is listed twice")]
    DuplicateJoint(String),
    #[error("unknown frame `{0}`")]
    UnknownFrame(String),
    #[error("unknown scene object `{0}`")]
    UnknownObject(String),
    #[error("expected {expected} values, got {got}")]
    WrongLength { expected: usize, got: usize },
    #[error("{what} is not finite ({value})")]
    NotFinite { what: String, value: f64 },
    #[error("invalid setting: {0}")]
    BadConfig(String),
    #[error("the simulation diverged: {0}")]
    Diverged(String),
    #[error("no force/torque sensor at frame `{0}`")]
    NoSensor(String),
}

impl SimError {
    /// A stable code such as `imp::sim::unknown-joint`.
    pub fn code(&self) -> &'static str {
        match self {
            SimError::Io { .. } => "imp::sim::io",
            SimError::BadUrdf(_) => "imp::sim::bad-urdf",
            SimError::UnknownJoint(_) => "imp::sim::unknown-joint",
            SimError::DuplicateJoint(_) => "imp::sim::duplicate-joint",
            SimError::UnknownFrame(_) => "imp::sim::unknown-frame",
            SimError::UnknownObject(_) => "imp::sim::unknown-object",
            SimError::WrongLength { .. } => "imp::sim::wrong-length",
            SimError::NotFinite { .. } => "imp::sim::not-finite",
            SimError::BadConfig(_) => "imp::sim::bad-config",
            SimError::Diverged(_) => "imp::sim::diverged",
            SimError::NoSensor(_) => "imp::sim::no-sensor",
        }
    }

    /// The shared diagnostic form, with a help line where one helps.
    pub fn to_diagnostic(&self) -> crate::diagnostics::Diagnostic {
        let d = crate::diagnostics::Diagnostic::error(self.code(), self.to_string());
        match self {
            SimError::UnknownJoint(_) => d.with_help("see SimWorld::joint_names for the joints"),
            SimError::UnknownFrame(_) => {
                d.with_help("any URDF link name is a frame; see SimWorld::frame_names")
            }
            SimError::Io { .. } => d.with_help("check the path to the URDF file"),
            SimError::NoSensor(_) => {
                d.with_help("register the frame first with SimWorld::add_ft_sensor")
            }
            _ => d,
        }
    }
}

/// Joint speeds beyond this (rad/s) mean the simulation has blown up.
pub const DIVERGED_JOINT_SPEED: f32 = 1e4;
/// Cloth particle speeds beyond this (m/s) mean the simulation has blown up.
pub const DIVERGED_PARTICLE_SPEED: f32 = 1e3;

/// Simulator settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Fixed timestep of [`SimWorld::step`] in seconds (the control period).
    pub dt: f64,
    /// Longest physics substep (s): a longer `dt` is split into equal substeps, since the
    /// cloth's springs need steps of about 1 ms.
    pub max_substep_dt: f64,
    /// Gravity for scene objects, and for the robot's links when `robot_gravity` is set.
    pub gravity: [f64; 3],
    /// Whether the robot's links fall under gravity. Off by default: the robot is taken to
    /// cancel gravity itself (as Baxter, Franka and KUKA do), so its links have gravity scale 0.
    /// A script's `compensate gravity` turns it on (and the controller then adds g(q)).
    pub robot_gravity: bool,
    /// Reflected motor inertia per joint name (kg·m², thesis Eqn 4.6), added to the
    /// mass-matrix diagonal. Empty by default: a script gives it with `armature ARM = ..`.
    pub armature: Vec<(String, f64)>,
    /// Damping for joints without `<dynamics damping>`.
    pub default_damping: f64,
    /// Overrides every joint's URDF damping when set.
    pub damping_override: Option<f64>,
    pub num_solver_iterations: usize,
    pub num_internal_pgs_iterations: usize,
    /// Seeds the small jitter of cloth particle positions; same seed, same trajectory.
    pub seed: u64,
    /// A gripped cloth particle tears free above this grip force (N).
    pub grip_tear_force: f64,
    /// A closed gripper grasps cloth particles within this distance of its frame (m)...
    pub grasp_radius: f64,
    /// ...at most this many, the nearest first (each held particle is a body on a joint to the
    /// arm while it is held: fewer is faster).
    pub max_grasp_particles: usize,
    /// Whether the robot's links collide with each other (links joined by a joint never do,
    /// nor does the fixed root with its chains). Off by default.
    pub self_collision: bool,
    /// Friction coefficient of the robot's link colliders (Rapier averages it with the other
    /// collider's).
    pub link_friction: f64,
    /// Restitution of the robot's link colliders.
    pub link_restitution: f64,
    /// Cut-off frequency (Hz) of the first-order low-pass filter on the force/torque sensors
    /// ([`SimWorld::tip_wrench`]).
    pub ft_cutoff_hz: f64,
}

impl Default for SimConfig {
    /// 1 ms steps, no armature, no gravity on the robot, one solver iteration with 4 internal
    /// PGS iterations (enough for the bolted bar, see the closure test).
    fn default() -> Self {
        SimConfig {
            dt: 1e-3,
            max_substep_dt: 1e-3,
            gravity: [0.0, 0.0, -9.81],
            robot_gravity: false,
            armature: Vec::new(),
            default_damping: 0.0,
            damping_override: None,
            num_solver_iterations: 1,
            num_internal_pgs_iterations: 4,
            seed: 0,
            grip_tear_force: 60.0,
            grasp_radius: 0.03,
            max_grasp_particles: 4,
            self_collision: false,
            link_friction: 0.8,
            link_restitution: 0.0,
            ft_cutoff_hz: 100.0,
        }
    }
}

impl SimConfig {
    /// The same settings with the reflected motor inertias switched off.
    pub fn without_armature(mut self) -> Self {
        self.armature.clear();
        self
    }

    fn validate(&self) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.1) {
            return Err(SimError::BadConfig(format!(
                "dt must be in (0, 0.1] s, got {}",
                self.dt
            )));
        }
        if !(self.max_substep_dt.is_finite() && self.max_substep_dt > 0.0) {
            return Err(SimError::BadConfig(format!(
                "max_substep_dt must be positive, got {}",
                self.max_substep_dt
            )));
        }
        if self.dt / self.max_substep_dt > 1000.0 {
            return Err(SimError::BadConfig(format!(
                "dt / max_substep_dt must be at most 1000, got {}",
                self.dt / self.max_substep_dt
            )));
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(SimError::BadConfig("gravity must be finite".into()));
        }
        for (name, a) in &self.armature {
            if !(a.is_finite() && *a >= 0.0) {
                return Err(SimError::BadConfig(format!(
                    "armature of `{name}` must be finite and ≥ 0"
                )));
            }
        }
        let d = [Some(self.default_damping), self.damping_override];
        if d.iter().flatten().any(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(SimError::BadConfig("damping must be finite and ≥ 0".into()));
        }
        if !(self.grasp_radius.is_finite() && self.grasp_radius >= 0.0)
            || self.grip_tear_force.is_nan()
            || self.grip_tear_force < 0.0
        {
            return Err(SimError::BadConfig(
                "grasp radius must be finite and ≥ 0, grip tear force ≥ 0 (may be infinite)".into(),
            ));
        }
        let material = [self.link_friction, self.link_restitution];
        if material.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(SimError::BadConfig(
                "link friction and restitution must be finite and ≥ 0".into(),
            ));
        }
        if !(self.ft_cutoff_hz.is_finite() && self.ft_cutoff_hz > 0.0) {
            return Err(SimError::BadConfig(format!(
                "the force/torque sensor cut-off must be a positive frequency, got {} Hz",
                self.ft_cutoff_hz
            )));
        }
        if self.num_solver_iterations == 0 || self.num_internal_pgs_iterations == 0 {
            return Err(SimError::BadConfig("solver iterations must be ≥ 1".into()));
        }
        Ok(())
    }
}

/// A scripted disturbance (see [`SimWorld::disturb`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Disturbance {
    /// Push the link carrying `frame` at the frame origin with a world-frame force (N) for
    /// `duration` seconds.
    Push {
        frame: String,
        force: [f64; 3],
        duration: f64,
    },
    /// Let go of whatever the gripper at `frame` holds (it stays open until closed again),
    /// and unbolt every bar bolted at that frame's link (the bar then falls).
    Release { gripper: String },
    /// Unbolt a bar by name: its joints go and it falls.
    Unbolt { object: String },
    /// Remove a scene object by name.
    Remove { object: String },
}

pub(crate) struct ActivePush {
    body: RigidBodyHandle,
    offset: Isometry3<f64>,
    force: Vector3<f64>,
    remaining: f64,
    /// Where (world) the force went in this substep, if it did.
    applied_at: Option<Vector3<f64>>,
}

/// The simulated world: robot, scene objects, cloth, grippers.
pub struct SimWorld {
    world: PhysicsWorld,
    robot: LoadedRobot,
    config: SimConfig,
    joint_names: Vec<String>,
    /// Caller order → index into `robot.joints`.
    order: Vec<usize>,
    /// Commanded torque per robot joint (robot order).
    tau: Vec<f64>,
    objects: Vec<Option<SceneObject>>,
    cloths: Vec<(ObjectId, Cloth)>,
    grippers: Vec<Gripper>,
    pushes: Vec<ActivePush>,
    /// Force/torque sensors, updated every substep.
    sensors: Vec<FtSensor>,
    /// Warnings from loading (collision meshes that could not be read).
    warnings: Vec<crate::diagnostics::Diagnostic>,
    time: f64,
    num_steps: u64,
    num_substeps: usize,
    substep_dt: f64,
    num_torn: usize,
    /// Whether the robot's link colliders are in the collision pipeline (see
    /// [`Self::sync_robot_colliders`]).
    robot_colliders_on: bool,
    /// Dynamic bodies the cloth pushed during the last substep (their forces are reset).
    cloth_loaded: Vec<RigidBodyHandle>,
    /// Scratch list of the colliders the cloth can touch.
    cloth_obstacles: Vec<cloth::Obstacle>,
}

impl SimWorld {
    /// Loads the robot from a URDF file; the root link is fixed to the world.
    pub fn load(urdf: &Path, config: SimConfig) -> Result<SimWorld, SimError> {
        let robot_desc = robot::read_urdf(urdf)?;
        Self::from_urdf(&robot_desc, urdf, config)
    }

    /// Builds the world around an already parsed URDF (`Model::urdf`, so that a command reads
    /// its script's URDF once); `urdf` is the file it came from, against which relative
    /// collision mesh paths resolve. The root link is fixed to the world.
    pub fn from_urdf(
        robot_desc: &urdf_rs::Robot,
        urdf: &Path,
        config: SimConfig,
    ) -> Result<SimWorld, SimError> {
        config.validate()?;
        let mut world = PhysicsWorld::new();
        world.gravity = vec_from_arr(config.gravity);
        let num_substeps = ((config.dt / config.max_substep_dt) - 1e-9).ceil().max(1.0) as usize;
        let substep_dt = config.dt / num_substeps as f64;
        world.integration_parameters.dt = substep_dt as f32;
        world.integration_parameters.num_solver_iterations = config.num_solver_iterations;
        world.integration_parameters.num_internal_pgs_iterations =
            config.num_internal_pgs_iterations;
        // Nothing in the scene moves fast enough to tunnel at 1 kHz: skip the CCD sweep.
        world.integration_parameters.max_ccd_substeps = 0;
        // Contacts are predicted 5 mm ahead instead of Rapier's 2 cm: cloth particles move less
        // than a millimetre per step, and the cloth hanging near the shoe and table then makes
        // far fewer speculative contacts (the shoeshine bench runs about twice as fast).
        world.integration_parameters.normalized_prediction_distance = 0.005;
        let collide = collide::LinkColliderOptions {
            urdf_path: urdf,
            friction: config.link_friction,
            restitution: config.link_restitution,
            self_collision: config.self_collision,
        };
        let mut robot = robot::insert_robot(
            robot_desc,
            config.default_damping,
            &collide,
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
        )?;
        let joint_names: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
        let warnings = std::mem::take(&mut robot.warnings);
        let mut sim = SimWorld {
            order: (0..joint_names.len()).collect(),
            tau: vec![0.0; joint_names.len()],
            world,
            robot,
            config,
            joint_names,
            objects: Vec::new(),
            cloths: Vec::new(),
            grippers: Vec::new(),
            pushes: Vec::new(),
            sensors: Vec::new(),
            warnings,
            time: 0.0,
            num_steps: 0,
            num_substeps,
            substep_dt,
            num_torn: 0,
            robot_colliders_on: true,
            cloth_loaded: Vec::new(),
            cloth_obstacles: Vec::new(),
        };
        sim.apply_joint_parameters()?;
        if sim.config.robot_gravity {
            for h in &sim.robot.bodies {
                if let Some(b) = sim.world.bodies.get_mut(*h) {
                    b.set_gravity_scale(1.0, true);
                }
            }
        }
        Ok(sim)
    }

    fn apply_joint_parameters(&mut self) -> Result<(), SimError> {
        let mut armature = vec![0.0; self.robot.joints.len()];
        for (name, a) in &self.config.armature {
            let k = self.joint_index(name).map_err(|_| {
                SimError::BadConfig(format!(
                    "the armature names joint `{name}`, which the robot does not have"
                ))
            })?;
            armature[k] = *a;
        }
        for &m in &self.robot.multibodies {
            let Some(mb) = self.world.multibody_joints.get_multibody_mut(m) else {
                return Err(SimError::BadUrdf("robot multibody missing".into()));
            };
            mb.damping_mut().fill(0.0);
            mb.armature_mut().fill(0.0);
            for (k, j) in self.robot.joints.iter().enumerate() {
                let d = self.config.damping_override.unwrap_or(j.damping);
                if j.multibody == m && j.dof < mb.damping().len() {
                    mb.damping_mut()[j.dof] = d as f32;
                    mb.armature_mut()[j.dof] = armature[k] as f32;
                }
            }
        }
        Ok(())
    }

    /// What went wrong while loading without stopping it: each collision mesh that could not
    /// be read (`imp::collision-mesh-unreadable`, naming the URDF file and the link, which
    /// then collides with nothing).
    pub fn load_warnings(&self) -> &[crate::diagnostics::Diagnostic] {
        &self.warnings
    }

    fn joint_index(&self, name: &str) -> Result<usize, SimError> {
        self.joint_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| SimError::UnknownJoint(name.to_string()))
    }

    /// The moving joints, in URDF order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Non-fixed URDF joints the simulator freezes at zero (prismatic, planar, floating; e.g.
    /// gripper fingers, whose grasp is modelled by [`Self::set_gripper`]).
    pub fn frozen_joints(&self) -> &[String] {
        &self.robot.frozen
    }

    /// Every URDF link name (each is a frame for [`Self::frame_pose`]).
    pub fn frame_names(&self) -> &[String] {
        &self.robot.frame_names
    }

    /// Where URDF link frame `name` sits: its (merged) body and its offset there.
    pub(crate) fn frame_info(&self, name: &str) -> Result<robot::FrameInfo, SimError> {
        self.robot
            .frames
            .get(name)
            .copied()
            .ok_or_else(|| SimError::UnknownFrame(name.to_string()))
    }

    /// The other links with collision shapes on the rigid body `link` is on (joined to it by
    /// fixed joints or joints the simulator freezes), in URDF order: their contacts count in a
    /// `contact_force` that names `link`.
    pub fn links_sharing_body(&self, link: &str) -> Result<Vec<String>, SimError> {
        let body = self.frame_info(link)?.body;
        Ok(self
            .robot
            .collision_links
            .iter()
            .filter(|l| *l != link && self.robot.frames.get(*l).is_some_and(|f| f.body == body))
            .cloned()
            .collect())
    }

    /// The joint damping (N·m·s/rad) and armature (kg·m²) in use, in the caller's joint order.
    pub fn joint_damping_armature(&self) -> (Vec<f64>, Vec<f64>) {
        self.order
            .iter()
            .map(|&k| {
                let j = &self.robot.joints[k];
                self.world
                    .multibody_joints
                    .get_multibody(j.multibody)
                    .map(|mb| (mb.damping()[j.dof] as f64, mb.armature()[j.dof] as f64))
                    .unwrap_or((0.0, 0.0))
            })
            .unzip()
    }

    /// Sets the joint order used by [`Self::read_state`], [`Self::set_state`] and
    /// [`Self::set_torques`]. Joints left out are passive (zero torque).
    pub fn set_joint_order<S: AsRef<str>>(&mut self, names: &[S]) -> Result<(), SimError> {
        let mut order = Vec::with_capacity(names.len());
        for n in names {
            let k = self.joint_index(n.as_ref())?;
            if order.contains(&k) {
                return Err(SimError::DuplicateJoint(n.as_ref().to_string()));
            }
            order.push(k);
        }
        self.order = order;
        for t in &mut self.tau {
            *t = 0.0;
        }
        Ok(())
    }

    /// Number of joints in the caller's order.
    pub fn num_joints(&self) -> usize {
        self.order.len()
    }

    pub fn dt(&self) -> f64 {
        self.config.dt
    }

    /// Simulated time since loading (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn num_steps(&self) -> u64 {
        self.num_steps
    }

    /// Physics substeps per [`Self::step`] and their length (s).
    pub fn substeps(&self) -> (usize, f64) {
        (self.num_substeps, self.substep_dt)
    }

    fn check_len(&self, got: usize) -> Result<(), SimError> {
        if got != self.order.len() {
            return Err(SimError::WrongLength {
                expected: self.order.len(),
                got,
            });
        }
        Ok(())
    }

    /// Joint positions (rad) and velocities (rad/s) in the caller's order.
    pub fn read_state(&self, q: &mut [f64], qd: &mut [f64]) -> Result<(), SimError> {
        self.check_len(q.len())?;
        self.check_len(qd.len())?;
        for (slot, &k) in self.order.iter().enumerate() {
            let j = &self.robot.joints[k];
            let Some(mb) = self.world.multibody_joints.get_multibody(j.multibody) else {
                return Err(SimError::Diverged("robot multibody missing".into()));
            };
            let v = mb.generalized_velocity();
            q[slot] = mb
                .link(j.link_id)
                .map(|l| l.joint().coords()[3] as f64)
                .unwrap_or(f64::NAN);
            qd[slot] = v[j.dof] as f64;
        }
        Ok(())
    }

    /// Teleports the robot to joint positions `q` with velocities `qd` (caller's order; joints
    /// left out keep their values).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        self.check_len(q.len())?;
        self.check_len(qd.len())?;
        for (slot, (a, b)) in q.iter().zip(qd).enumerate() {
            for (what, v) in [("q", a), ("qd", b)] {
                if !v.is_finite() {
                    return Err(SimError::NotFinite {
                        what: format!("{what} of `{}`", self.joint_names[self.order[slot]]),
                        value: *v,
                    });
                }
            }
        }
        for &m in &self.robot.multibodies {
            let Some(mb) = self.world.multibody_joints.get_multibody_mut(m) else {
                return Err(SimError::Diverged("robot multibody missing".into()));
            };
            let mut disp = vec![0.0f32; mb.ndofs()];
            for (slot, &k) in self.order.iter().enumerate() {
                let j = &self.robot.joints[k];
                if j.multibody != m {
                    continue;
                }
                let current = mb
                    .link(j.link_id)
                    .map(|l| l.joint().coords()[3] as f64)
                    .unwrap_or(0.0);
                disp[j.dof] = (q[slot] - current) as f32;
            }
            mb.apply_displacements(&disp);
            {
                let mut v = mb.generalized_velocity_mut();
                for (slot, &k) in self.order.iter().enumerate() {
                    let j = &self.robot.joints[k];
                    if j.multibody == m {
                        v[j.dof] = qd[slot] as f32;
                    }
                }
            }
            mb.forward_kinematics(&self.world.bodies, false);
            mb.update_rigid_bodies(&mut self.world.bodies, true);
        }
        Ok(())
    }

    /// Sets the joint torques (N·m, caller's order) applied from the next step on.
    pub fn set_torques(&mut self, tau: &[f64]) -> Result<(), SimError> {
        self.check_len(tau.len())?;
        if let Some((slot, t)) = tau.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(SimError::NotFinite {
                what: format!("torque of `{}`", self.joint_names[self.order[slot]]),
                value: *t,
            });
        }
        for (slot, &k) in self.order.iter().enumerate() {
            self.tau[k] = tau[slot];
        }
        Ok(())
    }

    /// World pose of any URDF link frame.
    pub fn frame_pose(&self, name: &str) -> Result<Isometry3<f64>, SimError> {
        let f = self.frame_info(name)?;
        let rb = self
            .world
            .bodies
            .get(f.body)
            .ok_or_else(|| SimError::UnknownFrame(name.to_string()))?;
        Ok(pose_to_na(rb.position()) * f.offset)
    }

    /// Advances the simulation by one timestep.
    ///
    /// A step longer than [`SimConfig::max_substep_dt`] runs as several equal physics substeps
    /// with the torques held (a zero-order hold, as on the real robot).
    pub fn step(&mut self) -> Result<(), SimError> {
        for _ in 0..self.num_substeps {
            self.substep()?;
        }
        self.time += self.config.dt;
        self.num_steps += 1;
        Ok(())
    }

    fn substep(&mut self) -> Result<(), SimError> {
        let dt = self.substep_dt;
        for h in &self.robot.bodies {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        // Joint torques: equal and opposite about the joint axis on child and parent.
        for (k, j) in self.robot.joints.iter().enumerate() {
            let t = self.tau[k];
            if t == 0.0 {
                continue;
            }
            let Some(child) = self.world.bodies.get(j.child) else {
                continue;
            };
            let axis = pose_to_na(child.position()).rotation * j.axis;
            let torque = vec_from_na(&(axis * t));
            if let Some(rb) = self.world.bodies.get_mut(j.child) {
                rb.add_torque(torque, true);
            }
            if let Some(rb) = self.world.bodies.get_mut(j.parent) {
                rb.add_torque(-torque, true);
            }
        }
        for p in &mut self.pushes {
            p.applied_at = None;
            if p.remaining <= 0.0 {
                continue;
            }
            if let Some(rb) = self.world.bodies.get_mut(p.body) {
                // The frame origin in the world (an isometry times a point, not a vector).
                let point = pose_to_na(rb.position()) * p.offset * Point3::origin();
                rb.add_force_at_point(vec_from_na(&p.force), vec_from_na(&point.coords), true);
                p.applied_at = Some(point.coords);
            }
            p.remaining -= dt;
        }
        self.cloth_before_step();
        self.sync_robot_colliders();
        self.world.step();
        self.cloth_after_step();
        // The sensors read this substep's pushes, so they run before the spent ones go.
        self.update_sensors();
        self.pushes.retain(|p| p.remaining > 0.0);
        self.tear_overloaded_grips();
        self.check_finite()
    }

    fn check_finite(&self) -> Result<(), SimError> {
        for &m in &self.robot.multibodies {
            if let Some(mb) = self.world.multibody_joints.get_multibody(m)
                && let Some(v) = mb
                    .generalized_velocity()
                    .iter()
                    .find(|v| !v.is_finite() || v.abs() > DIVERGED_JOINT_SPEED)
            {
                return Err(SimError::Diverged(format!(
                    "robot joint velocity reached {v} rad/s at t = {:.3} s",
                    self.time
                )));
            }
        }
        let limit = DIVERGED_PARTICLE_SPEED as f64;
        for (_, cloth) in &self.cloths {
            for (p, v) in cloth.pos.iter().zip(&cloth.vel) {
                if !(p.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite()))
                    || v.norm() > limit
                {
                    return Err(SimError::Diverged(format!(
                        "cloth `{}` became non-finite at t = {:.3} s",
                        cloth.spec.name, self.time
                    )));
                }
            }
        }
        Ok(())
    }

    /// A hash of the full simulated state (robot, objects, cloth) as exact bits.
    pub fn state_hash(&self) -> u64 {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let mut bodies: Vec<_> = self.world.bodies.iter().collect();
        bodies.sort_by_key(|(handle, _)| handle.into_raw_parts());
        for (handle, rb) in bodies {
            handle.into_raw_parts().hash(&mut h);
            let p = rb.position();
            for x in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                x.to_bits().hash(&mut h);
            }
            let v = rb.linvel();
            let w = rb.angvel();
            for x in [v.x, v.y, v.z, w.x, w.y, w.z] {
                x.to_bits().hash(&mut h);
            }
        }
        for (id, cloth) in &self.cloths {
            id.0.hash(&mut h);
            for x in cloth.pos.iter().chain(&cloth.vel).flat_map(|v| v.iter()) {
                x.to_bits().hash(&mut h);
            }
        }
        h.finish()
    }

    /// Applies a disturbance now.
    pub fn disturb(&mut self, d: &Disturbance) -> Result<(), SimError> {
        match d {
            Disturbance::Push {
                frame,
                force,
                duration,
            } => {
                let f = self.frame_info(frame)?;
                if force.iter().any(|x| !x.is_finite()) || !duration.is_finite() {
                    return Err(SimError::NotFinite {
                        what: "push force or duration".into(),
                        value: f64::NAN,
                    });
                }
                self.pushes.push(ActivePush {
                    body: f.body,
                    offset: f.offset,
                    force: Vector3::from(*force),
                    remaining: duration.max(0.0),
                    applied_at: None,
                });
                Ok(())
            }
            Disturbance::Release { gripper } => {
                self.set_gripper(gripper, false)?;
                self.unbolt_at(gripper)
            }
            Disturbance::Unbolt { object } => {
                let id = self.object_id(object)?;
                self.unbolt(id)
            }
            Disturbance::Remove { object } => {
                let id = self.object_id(object)?;
                self.remove_object(id)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_validation_rejects_bad_values() {
        let c = SimConfig {
            dt: f64::NAN,
            ..SimConfig::default()
        };
        assert_eq!(c.validate().unwrap_err().code(), "imp::sim::bad-config");
        let c = SimConfig {
            num_internal_pgs_iterations: 0,
            ..SimConfig::default()
        };
        assert!(c.validate().is_err());
        assert!(SimConfig::default().validate().is_ok());
    }

    #[test]
    fn the_world_can_move_to_another_thread() {
        fn is_send<T: Send>() {}
        is_send::<SimWorld>();
    }
}
