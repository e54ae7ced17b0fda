//! Binding a controller to a robot `Model`: builds chain specs from model chains and fills each tick's frame poses, LOCAL_WORLD_ALIGNED chain Jacobians and chain dynamics from the model's `Data`, without allocating.

use super::controller::{ChainSpec, ControlData, ControllerSpec};
use super::error::{ControlError, check_len};
use crate::model::{
    Chain, Data, Model, ReferenceFrame, calc_chain_jacobian, calc_chain_placement, calc_coriolis,
    calc_joint_kinematics, calc_mass_matrix, calc_rnea,
};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion};

/// A controller chain over the joints of a model chain.
pub fn chain_spec(name: &str, chain: &Chain) -> ChainSpec {
    ChainSpec {
        name: name.to_string(),
        dofs: chain.dofs().to_vec(),
    }
}

/// Buffers for [`RobotBinding::calc_jdot_qdot`], made once by [`RobotBinding::make_scratch`].
#[derive(Clone, Debug)]
pub struct BindingScratch {
    q: DVector<f64>,
    jacobians: Vec<DMatrix<f64>>,
}

/// The model chains behind a controller's frame slots: frame slot `i` is the tip of
/// `frame_chains[i]`, whose joints must be the joints of the slot's controller chain. All
/// chains share one base frame, so poses and Jacobians are in one coordinate system.
#[derive(Clone, Debug)]
pub struct RobotBinding {
    frame_chains: Vec<Chain>,
    /// One model chain per controller chain (for the dynamics).
    chains: Vec<Chain>,
    zeros: Vec<f64>,
}

impl RobotBinding {
    /// `chains[c]` is the model chain of controller chain `c`; `frame_chains[f]` ends at frame slot `f`.
    pub fn new(
        model: &Model,
        spec: &ControllerSpec,
        chains: Vec<Chain>,
        frame_chains: Vec<Chain>,
    ) -> Result<Self, ControlError> {
        if spec.num_dof != model.num_dofs() {
            return Err(ControlError::SizeMismatch {
                what: "controller degrees of freedom vs the model's".into(),
                expected: model.num_dofs(),
                got: spec.num_dof,
            });
        }
        if chains.len() != spec.chains.len() {
            return Err(ControlError::SizeMismatch {
                what: "model chains".into(),
                expected: spec.chains.len(),
                got: chains.len(),
            });
        }
        if frame_chains.len() != spec.frames.len() {
            return Err(ControlError::SizeMismatch {
                what: "frame chains".into(),
                expected: spec.frames.len(),
                got: frame_chains.len(),
            });
        }
        for (ci, (c, s)) in chains.iter().zip(&spec.chains).enumerate() {
            if c.dofs() != s.dofs.as_slice() {
                return Err(ControlError::BadDof {
                    chain: ci,
                    dof: c.dofs().first().copied().unwrap_or(0),
                    num_dof: model.num_dofs(),
                });
            }
        }
        let base = chains.first().map(|c| c.base());
        for (fc, f) in frame_chains.iter().zip(&spec.frames) {
            if fc.dofs() != spec.chains[f.chain].dofs.as_slice() {
                return Err(ControlError::SizeMismatch {
                    what: format!("joints of the model chain behind frame `{}`", f.name),
                    expected: spec.chains[f.chain].dofs.len(),
                    got: fc.num_dofs(),
                });
            }
            if Some(fc.base()) != base {
                return Err(ControlError::BadIndex {
                    what: format!(
                        "base frame of the chain behind frame `{}` (all chains need one base)",
                        f.name
                    ),
                    index: fc.base().0,
                    count: model.frames().len(),
                });
            }
        }
        Ok(RobotBinding {
            frame_chains,
            chains,
            zeros: vec![0.0; model.num_dofs()],
        })
    }

    /// Joint kinematics at `cdata.q`, then every frame slot's pose (in the shared base frame)
    /// and its LOCAL_WORLD_ALIGNED chain Jacobian. Errors (instead of panicking in the model)
    /// if `cdata` does not fit the model.
    pub fn calc_frames(
        &self,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
    ) -> Result<(), ControlError> {
        self.check_sizes(model, cdata)?;
        calc_joint_kinematics(model, mdata, cdata.q.as_slice());
        for (fc, fs) in self.frame_chains.iter().zip(cdata.frames.iter_mut()) {
            let pose = calc_chain_placement(model, mdata, fc);
            fs.pose = Isometry3::from_parts(
                Translation3::from(pose.translation.vector),
                UnitQuaternion::from_rotation_matrix(&pose.rotation),
            );
            calc_chain_jacobian(
                model,
                mdata,
                fc,
                ReferenceFrame::LocalWorldAligned,
                &mut fs.jacobian,
            );
        }
        Ok(())
    }

    fn check_sizes(&self, model: &Model, cdata: &ControlData) -> Result<(), ControlError> {
        check_len("q", model.num_dofs(), cdata.q.len())?;
        check_len("qdot", model.num_dofs(), cdata.qdot.len())?;
        check_len("frame states", self.frame_chains.len(), cdata.frames.len())?;
        check_len("chain dynamics", self.chains.len(), cdata.dynamics.len())
    }

    /// The chain blocks of the mass matrix and of `C q̇ + g` (for inertia shaping). Call after
    /// [`RobotBinding::calc_frames`].
    pub fn calc_dynamics(
        &self,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
    ) -> Result<(), ControlError> {
        self.calc_plant_dynamics(model, mdata, cdata, true, &[])
    }

    /// [`RobotBinding::calc_dynamics`] for the plant the robot is: with `gravity` false the bias
    /// is `C q̇` alone (the robot, or the runtime's `compensate gravity`, cancels g), and
    /// `armature` (one value per model DOF, or empty) is added to the mass matrix's diagonal,
    /// as the motors' reflected inertia is. Allocates nothing.
    pub fn calc_plant_dynamics(
        &self,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
        gravity: bool,
        armature: &[f64],
    ) -> Result<(), ControlError> {
        self.check_sizes(model, cdata)?;
        calc_mass_matrix(model, mdata);
        for (d, a) in armature.iter().enumerate().take(model.num_dofs()) {
            mdata.mass_matrix[(d, d)] += a;
        }
        for (c, d) in self.chains.iter().zip(cdata.dynamics.iter_mut()) {
            c.gather_matrix(&mdata.mass_matrix, &mut d.mass_matrix);
        }
        if gravity {
            calc_rnea(model, mdata, cdata.qdot.as_slice(), &self.zeros);
        } else {
            calc_coriolis(model, mdata, cdata.qdot.as_slice());
        }
        for (c, d) in self.chains.iter().zip(cdata.dynamics.iter_mut()) {
            c.gather(mdata.tau.as_slice(), d.bias.as_mut_slice());
        }
        Ok(())
    }

    /// Buffers for [`RobotBinding::calc_jdot_qdot`].
    pub fn make_scratch(&self, model: &Model) -> BindingScratch {
        BindingScratch {
            q: DVector::zeros(model.num_dofs()),
            jacobians: self
                .frame_chains
                .iter()
                .map(|c| DMatrix::zeros(6, c.num_dofs()))
                .collect(),
        }
    }

    /// `J̇ q̇` of every frame slot (the frame's acceleration at zero joint acceleration), by a
    /// central difference of `J q̇` along `q ± h q̇`; used by inertia shaping. It runs the forward
    /// kinematics twice at perturbed positions, so call it *before* [`RobotBinding::calc_frames`].
    pub fn calc_jdot_qdot(
        &self,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
        scratch: &mut BindingScratch,
    ) -> Result<(), ControlError> {
        self.check_sizes(model, cdata)?;
        check_len("scratch joints", model.num_dofs(), scratch.q.len())?;
        for fs in cdata.frames.iter_mut() {
            fs.jdot_qdot.fill(0.0);
        }
        let vmax = cdata.qdot.amax();
        if vmax == 0.0 || !vmax.is_finite() {
            return Ok(());
        }
        let h = 1e-5 / vmax;
        for (sign, weight) in [(1.0, 0.5 / h), (-1.0, -0.5 / h)] {
            for k in 0..scratch.q.len() {
                scratch.q[k] = cdata.q[k] + sign * h * cdata.qdot[k];
            }
            calc_joint_kinematics(model, mdata, scratch.q.as_slice());
            for ((fc, fs), j) in self
                .frame_chains
                .iter()
                .zip(cdata.frames.iter_mut())
                .zip(scratch.jacobians.iter_mut())
            {
                calc_chain_jacobian(model, mdata, fc, ReferenceFrame::LocalWorldAligned, j);
                for (c, d) in fc.dofs().iter().enumerate() {
                    for r in 0..6 {
                        fs.jdot_qdot[r] += weight * j[(r, c)] * cdata.qdot[*d];
                    }
                }
            }
        }
        Ok(())
    }
}
