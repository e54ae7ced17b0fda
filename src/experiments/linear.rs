//! What the model predicts a step trial reads (thesis Ch. 4): the full joint-space model of each
//! arm linearised at the Table 4.2 pose, alone or bolted to the other through the rigid linkage,
//! stepped by 5 cm in x0 and fitted with the same 1-DOF fit as the simulated trials.
//!
//! Each arm is `(M + I_r) q̈ + (Jᵀ B_x J + B_q + B_f) q̇ + (Jᵀ K_x J + K_q) q = Jᵀ K_x Δx0`
//! (Eqn 4.1 about an equilibrium, with the URDF's damping as `B_f` and the reflected inertias
//! of Eqn 4.6 as `I_r`). Bolting keeps the two hands' twists at the linkage midpoint equal, so
//! the bolted system lives in the null space of that 6×14 constraint. The response is the exact
//! zero-order-hold discretisation of the linear system, so the prediction has no integration
//! error of its own.

use super::fit::calc_step_fit;
use super::thesis;
use crate::diagnostics::Diagnostic;
use crate::model::analysis::diag;
use crate::model::{Data, Model};
use crate::model::{
    ReferenceFrame, calc_forward_kinematics, calc_frame_jacobian, calc_mass_matrix,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// A linear second-order system `M z̈ + B ż + K z = f`, observed as `y = c·z`.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// Generalised force of the reference step.
    pub force: DVector<f64>,
    /// Row that reads the observed coordinate from `z`.
    pub output: DVector<f64>,
}

/// The 1-DOF fit of a predicted step response.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Prediction {
    /// Static stiffness along the observed coordinate, N/m (`1 / c K⁻¹ cᵀ`).
    pub k: f64,
    pub b: f64,
    pub m: f64,
    /// RMS residual of the 1-DOF fit, m.
    pub rms: f64,
}

/// Predictions for one stiffness setting.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Predictions {
    pub left: Prediction,
    pub right: Prediction,
    pub linkage: Prediction,
    /// The left arm alone with its hand's y, roll and yaw held, the motions the bolted linkage
    /// holds by symmetry: if the bar's constraint explains why damping does not add up, this
    /// reads half the linkage.
    pub left_held: Prediction,
    /// The arms and the linkage again without the URDF's joint damping `B_f` and the reflected
    /// inertias `I_r`: the rigid links and the controller alone.
    pub bare_left: Prediction,
    pub bare_right: Prediction,
    pub bare_linkage: Prediction,
}

fn linear_error(message: impl Into<String>) -> Diagnostic {
    Diagnostic::error("imp::sysid", message)
}

impl LinearSystem {
    /// The same system restricted to `z = Z w` (columns of `Z` span the allowed motions).
    fn restricted(&self, z: &DMatrix<f64>) -> LinearSystem {
        let zt = z.transpose();
        LinearSystem {
            mass: &zt * &self.mass * z,
            damping: &zt * &self.damping * z,
            stiffness: &zt * &self.stiffness * z,
            force: &zt * &self.force,
            output: &zt * &self.output,
        }
    }

    /// Static stiffness along the output, `1 / (c K⁻¹ cᵀ)`.
    pub fn calc_static_stiffness(&self) -> Option<f64> {
        let x = self.stiffness.clone().lu().solve(&self.output)?;
        let c = self.output.dot(&x);
        (c > 0.0).then(|| 1.0 / c)
    }

    /// Output samples every `dt` from 0 to `duration` after the step (exact for a held force).
    pub fn calc_step_response(&self, dt: f64, duration: f64) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = self.mass.nrows();
        let minv = self.mass.clone().try_inverse()?;
        // Augmented state [z, ż, 1]: its exponential holds both the transition and the input.
        let mut a = DMatrix::zeros(2 * n + 1, 2 * n + 1);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n))
            .copy_from(&(-&minv * &self.stiffness));
        a.view_mut((n, n), (n, n))
            .copy_from(&(-&minv * &self.damping));
        a.view_mut((n, 2 * n), (n, 1))
            .copy_from(&(&minv * &self.force));
        let phi = (a * dt).exp();
        if !phi.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut s = DVector::zeros(2 * n + 1);
        s[2 * n] = 1.0;
        let num = (duration / dt).round() as usize + 1;
        let (mut t, mut y) = (Vec::with_capacity(num), Vec::with_capacity(num));
        for i in 0..num {
            t.push(i as f64 * dt);
            y.push(self.output.dot(&s.rows(0, n)));
            s = &phi * s;
        }
        Some((t, y))
    }

    /// Predicted response fitted by k/(m s² + b s + k) with k fixed at the static stiffness.
    pub fn calc_prediction(&self, step: f64, duration: f64) -> Option<Prediction> {
        let k = self.calc_static_stiffness()?;
        let (t, y) = self.calc_step_response(2e-3, duration)?;
        let y: Vec<f64> = y.iter().map(|v| v * step).collect();
        let fit = calc_step_fit(k, step, &t, &y, 30.0, 5.0)?;
        Some(Prediction {
            k,
            b: fit.b,
            m: fit.m,
            rms: fit.rms,
        })
    }
}

/// Orthonormal basis of the null space of `c` (from the eigenvectors of cᵀc).
fn calc_null_space(c: &DMatrix<f64>) -> DMatrix<f64> {
    let ctc = c.transpose() * c;
    let scale = ctc.diagonal().amax().max(1.0);
    let eig = ctc.symmetric_eigen();
    let cols: Vec<DVector<f64>> = (0..eig.eigenvalues.len())
        .filter(|&i| eig.eigenvalues[i].abs() < 1e-10 * scale)
        .map(|i| eig.eigenvectors.column(i).into_owned())
        .collect();
    if cols.is_empty() {
        return DMatrix::zeros(c.ncols(), 0);
    }
    DMatrix::from_columns(&cols)
}

/// One arm at its nominal pose: its joint-space system and where its hand is.
struct ArmModel {
    system: LinearSystem,
    jacobian: DMatrix<f64>,
    hand: Vector3<f64>,
}

fn arm_model(
    model: &Model,
    data: &Data,
    tip: &str,
    joints: &[String],
    stiffness: f64,
    bare: bool,
) -> Result<ArmModel, Diagnostic> {
    let frame = model.find_frame(tip)?;
    let dofs = joints
        .iter()
        .map(|j| model.find_dof(j))
        .collect::<Result<Vec<_>, _>>()?;
    if dofs.len() != thesis::KQ.len() {
        return Err(linear_error(format!(
            "the `{tip}` chain has {} joints, the thesis's gains are for 7",
            dofs.len()
        )));
    }
    let mut full = DMatrix::zeros(6, model.num_dofs());
    calc_frame_jacobian(
        model,
        data,
        frame,
        ReferenceFrame::LocalWorldAligned,
        &mut full,
    );
    let n = dofs.len();
    let jacobian = DMatrix::from_fn(6, n, |r, c| full[(r, dofs[c])]);
    let friction = if bare {
        vec![0.0; model.num_dofs()]
    } else {
        model.damping()
    };
    let armature = if bare {
        [0.0; 7]
    } else {
        thesis::REFLECTED_INERTIA
    };
    let mass =
        DMatrix::from_fn(n, n, |r, c| data.mass_matrix[(dofs[r], dofs[c])]) + diag(&armature);
    let r = thesis::ROT_STIFFNESS;
    let kx = diag(&[stiffness, stiffness, stiffness, r, r, r]);
    let bx = diag(&thesis::BX);
    let jt = jacobian.transpose();
    let kq = diag(&thesis::KQ);
    let bq_total: Vec<f64> = (0..n).map(|i| thesis::BQ[i] + friction[dofs[i]]).collect();
    let bq = diag(&bq_total);
    let mut dx0 = DVector::zeros(6);
    dx0[0] = 1.0;
    let system = LinearSystem {
        stiffness: &jt * &kx * &jacobian + kq,
        damping: &jt * &bx * &jacobian + bq,
        mass,
        force: &jt * &kx * dx0,
        output: jacobian.row(0).transpose(),
    };
    let hand = data.frame_placement(frame).translation.vector;
    Ok(ArmModel {
        system,
        jacobian,
        hand,
    })
}

/// Maps a twist at `from` (linear, angular) to the twist of the same body at `to`.
fn calc_twist_transfer(from: &Vector3<f64>, to: &Vector3<f64>) -> DMatrix<f64> {
    let r = to - from;
    let mut x = DMatrix::identity(6, 6);
    // v_to = v_from + ω × r = v_from − [r]× ω
    x.view_mut((0, 3), (3, 3)).copy_from(&(-r.cross_matrix()));
    x
}

/// The four systems of one plant: each arm, the bolted pair, and the left arm held.
struct Systems {
    left: LinearSystem,
    right: LinearSystem,
    linkage: LinearSystem,
    left_held: LinearSystem,
}

fn calc_systems(
    model: &Model,
    data: &Data,
    arms: &[(String, Vec<String>); 2],
    stiffness: f64,
    bare: bool,
) -> Result<Systems, Diagnostic> {
    let left = arm_model(model, data, &arms[0].0, &arms[0].1, stiffness, bare)?;
    let right = arm_model(model, data, &arms[1].0, &arms[1].1, stiffness, bare)?;

    // Held: the left hand may not move along y nor turn about x or z.
    let held_rows = DMatrix::from_fn(3, 7, |r, c| left.jacobian[([1, 3, 5][r], c)]);
    let left_held = left.system.restricted(&calc_null_space(&held_rows));

    // Bolted: both hands' twists at the midpoint agree; the bar rides on the left hand.
    let mid = 0.5 * (left.hand + right.hand);
    let jl = calc_twist_transfer(&left.hand, &mid) * &left.jacobian;
    let jr = calc_twist_transfer(&right.hand, &mid) * &right.jacobian;
    let mut c = DMatrix::zeros(6, 14);
    c.view_mut((0, 0), (6, 7)).copy_from(&jl);
    c.view_mut((0, 7), (6, 7)).copy_from(&(-&jr));
    let axis = (right.hand - left.hand).normalize();
    let ml = thesis::LINKAGE_MASS;
    let length = (right.hand - left.hand).norm();
    let mut bar = DMatrix::zeros(6, 6);
    bar.view_mut((0, 0), (3, 3))
        .copy_from(&(Matrix3::identity() * ml));
    bar.view_mut((3, 3), (3, 3)).copy_from(
        &((Matrix3::identity() - axis * axis.transpose()) * (ml * length * length / 12.0)),
    );
    let block = |a: &DMatrix<f64>, b: &DMatrix<f64>| {
        let mut m = DMatrix::zeros(14, 14);
        m.view_mut((0, 0), (7, 7)).copy_from(a);
        m.view_mut((7, 7), (7, 7)).copy_from(b);
        m
    };
    let mut jl_full = DMatrix::zeros(6, 14);
    jl_full.view_mut((0, 0), (6, 7)).copy_from(&jl);
    let mut force = DVector::zeros(14);
    force.rows_mut(0, 7).copy_from(&left.system.force);
    force.rows_mut(7, 7).copy_from(&right.system.force);
    let linkage = LinearSystem {
        mass: block(&left.system.mass, &right.system.mass) + jl_full.transpose() * bar * &jl_full,
        damping: block(&left.system.damping, &right.system.damping),
        stiffness: block(&left.system.stiffness, &right.system.stiffness),
        force,
        output: jl_full.row(0).transpose(),
    }
    .restricted(&calc_null_space(&c));
    Ok(Systems {
        left: left.system,
        right: right.system,
        linkage,
        left_held,
    })
}

/// Predicted 1-DOF fits of `step` m steps in x0 over `duration` s at one stiffness setting,
/// for the arms whose tips and joints are `arms` (left, right) at the Table 4.2 pose, with the
/// URDF's joint damping and the reflected inertias if `joint_losses` (the `bare_*` fits never
/// have them).
pub fn calc_predictions(
    model: &Model,
    arms: &[(String, Vec<String>); 2],
    stiffness: f64,
    step: f64,
    duration: f64,
    joint_losses: bool,
) -> Result<Predictions, Diagnostic> {
    let mut q = vec![0.0; model.num_dofs()];
    for ((_, joints), q0) in arms.iter().zip([&thesis::Q0_LEFT, &thesis::Q0_RIGHT]) {
        for (j, v) in joints.iter().zip(q0.iter()) {
            q[model.find_dof(j)?] = *v;
        }
    }
    let mut data = Data::new(model);
    calc_forward_kinematics(model, &mut data, &q);
    calc_mass_matrix(model, &mut data);
    let predict = |s: &LinearSystem, what: &str| {
        s.calc_prediction(step.abs(), duration)
            .ok_or_else(|| linear_error(format!("the linearised {what} has no step response")))
    };
    let full = calc_systems(model, &data, arms, stiffness, !joint_losses)?;
    let bare = calc_systems(model, &data, arms, stiffness, true)?;
    Ok(Predictions {
        left: predict(&full.left, "left arm")?,
        right: predict(&full.right, "right arm")?,
        linkage: predict(&full.linkage, "bolted linkage")?,
        left_held: predict(&full.left_held, "held left arm")?,
        bare_left: predict(&bare.left, "bare left arm")?,
        bare_right: predict(&bare.right, "bare right arm")?,
        bare_linkage: predict(&bare.linkage, "bare bolted linkage")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::fit::calc_unit_step;

    fn one_dof(k: f64, b: f64, m: f64) -> LinearSystem {
        let s = |v: f64| DMatrix::from_element(1, 1, v);
        LinearSystem {
            mass: s(m),
            damping: s(b),
            stiffness: s(k),
            force: DVector::from_element(1, k),
            output: DVector::from_element(1, 1.0),
        }
    }

    #[test]
    fn one_dof_response_is_the_analytic_step() {
        let sys = one_dof(500.0, 31.4, 4.4);
        let (t, y) = sys.calc_step_response(1e-3, 2.0).unwrap();
        assert_eq!(t.len(), 2001);
        for (t, y) in t.iter().zip(&y) {
            let want = calc_unit_step(500.0, 31.4, 4.4, *t);
            assert!((y - want).abs() < 1e-9, "t {t}: {y} vs {want}");
        }
        let p = sys.calc_prediction(0.05, 3.0).unwrap();
        assert!((p.k - 500.0).abs() < 1e-9);
        assert!(
            (p.b - 31.4).abs() < 1e-3 && (p.m - 4.4).abs() < 1e-3,
            "{p:?}"
        );
    }

    #[test]
    fn two_bolted_masses_read_as_one_with_summed_parameters() {
        // Two 1-DOF systems bolted together (z1 = z2) read as one with summed k, b and m.
        let sys = LinearSystem {
            mass: DMatrix::from_diagonal(&DVector::from_column_slice(&[4.0, 6.0])),
            damping: DMatrix::from_diagonal(&DVector::from_column_slice(&[30.0, 40.0])),
            stiffness: DMatrix::from_diagonal(&DVector::from_column_slice(&[500.0, 500.0])),
            force: DVector::from_column_slice(&[500.0, 500.0]),
            output: DVector::from_column_slice(&[1.0, 0.0]),
        };
        let bolt = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
        let z = calc_null_space(&bolt);
        assert_eq!(z.ncols(), 1);
        let p = sys.restricted(&z).calc_prediction(0.05, 3.0).unwrap();
        assert!((p.k - 1000.0).abs() < 1e-6, "{p:?}");
        assert!(
            (p.b - 70.0).abs() < 1e-3 && (p.m - 10.0).abs() < 1e-3,
            "{p:?}"
        );
    }
}
