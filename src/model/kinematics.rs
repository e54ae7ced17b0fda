//! Forward kinematics and frame Jacobians (world-aligned and body), over the whole tree or a [`Chain`].

use super::spatial::Motion;
use super::{Chain, Data, FrameId, JointKind, Model, ReferenceFrame};
use nalgebra::{DMatrix, IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

/// Rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
#[inline]
fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Position of every movable joint (including mimic joints) from the independent coordinates.
#[inline]
pub(crate) fn joint_coordinate(j: &super::Joint, q: &[f64]) -> f64 {
    match &j.mimic {
        Some(m) => m.multiplier * q[m.dof] + m.offset,
        None => q[j.dof],
    }
}

fn check_len(what: &str, got: usize, model: &Model) {
    assert_eq!(
        got,
        model.num_dofs(),
        "{what} has {got} entries but robot `{}` has {} degrees of freedom",
        model.name,
        model.num_dofs()
    );
}

/// Computes the placement of every body and frame in the root frame, and each joint's motion
/// subspace, for configuration `q` (length `model.num_dofs()`). Allocates nothing.
///
/// # Panics
/// If `q` has the wrong length (a programming error, not bad input).
pub fn calc_forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    calc_joint_kinematics(model, data, q);
    for (k, f) in model.frames.iter().enumerate() {
        data.frame_placements[k] = data.body_placements[f.body.0] * f.placement;
    }
}

/// Like [`calc_forward_kinematics`] but leaves `data.frame_placements` untouched: it updates only
/// the body placements and motion subspaces, which is all that Jacobians, [`calc_frame_placement`],
/// the mass matrix and RNEA need. Cheaper on models with many frames.
pub fn calc_joint_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    check_len("q", q.len(), model);
    for (i, j) in model.joints.iter().enumerate() {
        let qi = joint_coordinate(j, q);
        data.joint_q[i] = qi;
        let parent = &data.body_placements[j.parent.0];
        let pr = parent.rotation.matrix();
        let pt = parent.translation.vector;
        let xr = j.placement.rotation.matrix();
        let xt = j.placement.translation.vector;
        // o = parent * placement * motion(qi)
        let base_r = pr * xr;
        let base_t = pr * xt + pt;
        let (r, t, s) = match &j.kind {
            JointKind::Revolute { axis } => {
                let (r, w) = if axis.x == 0.0 && axis.y == 0.0 {
                    // About ±z (most URDF joints): rotate two columns, 12 multiplications.
                    let (s, c) = (axis.z * qi).sin_cos();
                    let (c0, c1, c2) = (base_r.column(0), base_r.column(1), base_r.column(2));
                    let n0 = c0 * c + c1 * s;
                    let n1 = c1 * c - c0 * s;
                    (
                        Matrix3::from_columns(&[n0, n1, c2.into_owned()]),
                        c2 * axis.z,
                    )
                } else {
                    (base_r * axis_rotation(axis, qi), base_r * axis)
                };
                (
                    r,
                    base_t,
                    Motion {
                        lin: base_t.cross(&w),
                        ang: w,
                    },
                )
            }
            JointKind::Prismatic { axis } => {
                let d = base_r * axis;
                (
                    base_r,
                    base_t + d * qi,
                    Motion {
                        lin: d,
                        ang: Vector3::zeros(),
                    },
                )
            }
        };
        data.body_placements[i + 1] =
            IsometryMatrix3::from_parts(Translation3::from(t), Rotation3::from_matrix_unchecked(r));
        data.subspaces[i + 1] = s;
    }
}

/// Placement of frame `frame` in the root frame from the body placements of the last
/// [`calc_joint_kinematics`] or [`calc_forward_kinematics`].
#[inline]
pub fn calc_frame_placement(model: &Model, data: &Data, frame: FrameId) -> IsometryMatrix3<f64> {
    let f = &model.frames[frame.0];
    data.body_placements[f.body.0] * f.placement
}

fn ensure_shape(out: &mut DMatrix<f64>, rows: usize, cols: usize) {
    if out.shape() != (rows, cols) {
        *out = DMatrix::zeros(rows, cols);
    } else {
        out.fill(0.0);
    }
}

/// Writes column `col` of `out` (adding `scale` times) the motion `s` moved to point `p` and
/// rotated by `rt` (a transposed rotation, or `None` for world axes).
#[inline]
fn add_column(
    out: &mut DMatrix<f64>,
    col: usize,
    s: &Motion,
    p: &Vector3<f64>,
    rt: Option<&Matrix3<f64>>,
    scale: f64,
) {
    let mut lin = s.lin + s.ang.cross(p);
    let mut ang = s.ang;
    if let Some(rt) = rt {
        lin = rt * lin;
        ang = rt * ang;
    }
    for r in 0..3 {
        out[(r, col)] += scale * lin[r];
        out[(r + 3, col)] += scale * ang[r];
    }
}

/// The 6×num_dofs Jacobian of `frame` (rows `[linear; angular]`): with
/// [`ReferenceFrame::LocalWorldAligned`] in root-frame axes at the frame origin, with
/// [`ReferenceFrame::Local`] in the frame's own axes. Needs [`calc_forward_kinematics`] (or [`calc_joint_kinematics`]) first.
/// `out` is resized only if its shape is wrong.
pub fn calc_frame_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    reference: ReferenceFrame,
    out: &mut DMatrix<f64>,
) {
    ensure_shape(out, 6, model.num_dofs());
    let f = &model.frames[frame.0];
    let pose = calc_frame_placement(model, data, frame);
    let p = pose.translation.vector;
    let rt = pose.rotation.matrix().transpose();
    let rt = (reference == ReferenceFrame::Local).then_some(&rt);
    for b in model.support(f.body) {
        let j = &model.joints[b.0 - 1];
        let scale = j.mimic.map_or(1.0, |m| m.multiplier);
        add_column(out, j.dof, &data.subspaces[b.0], &p, rt, scale);
    }
}

/// Pose of the chain's tip in its base frame from the frame placements of the last
/// [`calc_forward_kinematics`] (use [`calc_chain_placement`] after [`calc_joint_kinematics`]).
pub fn calc_chain_pose(data: &Data, chain: &Chain) -> IsometryMatrix3<f64> {
    data.frame_placements[chain.base().0].inv_mul(&data.frame_placements[chain.tip().0])
}

/// Pose of the chain's tip in its base frame from the body placements of the last
/// [`calc_joint_kinematics`] or [`calc_forward_kinematics`].
pub fn calc_chain_placement(model: &Model, data: &Data, chain: &Chain) -> IsometryMatrix3<f64> {
    let base = calc_frame_placement(model, data, chain.base());
    base.inv_mul(&calc_frame_placement(model, data, chain.tip()))
}

/// The 6×chain.num_dofs() Jacobian of the chain's tip relative to its base: with
/// [`ReferenceFrame::LocalWorldAligned`] in the base frame's axes at the tip origin, with
/// [`ReferenceFrame::Local`] in the tip's axes. Column `k` belongs to `chain.dofs()[k]`.
/// Needs [`calc_forward_kinematics`] first; `out` is resized only if its shape is wrong.
pub fn calc_chain_jacobian(
    model: &Model,
    data: &Data,
    chain: &Chain,
    reference: ReferenceFrame,
    out: &mut DMatrix<f64>,
) {
    ensure_shape(out, 6, chain.num_dofs());
    let tip = calc_frame_placement(model, data, chain.tip());
    let p = tip.translation.vector;
    let rt = match reference {
        ReferenceFrame::LocalWorldAligned => calc_frame_placement(model, data, chain.base())
            .rotation
            .matrix()
            .transpose(),
        ReferenceFrame::Local => tip.rotation.matrix().transpose(),
    };
    for c in chain.columns() {
        add_column(
            out,
            c.column,
            &data.subspaces[c.body.0],
            &p,
            Some(&rt),
            c.scale,
        );
    }
}
