//! Reading, copying and interpolating an element's gains without allocating.

use crate::control::ElementParams;
use nalgebra::DMatrix;

fn lerp_into(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, s: f64) {
    for ((o, x), y) in out.iter_mut().zip(a.iter()).zip(b.iter()) {
        *o = x + (y - x) * s;
    }
}

pub(crate) fn gains_of(p: &ElementParams) -> (DMatrix<f64>, DMatrix<f64>) {
    match p {
        ElementParams::Cartesian(c) => (
            DMatrix::from_iterator(6, 6, c.stiffness.iter().copied()),
            DMatrix::from_iterator(6, 6, c.damping.iter().copied()),
        ),
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            (j.stiffness.clone(), j.damping.clone())
        }
        ElementParams::TwoFrame(t) => (
            DMatrix::from_element(1, 1, t.stiffness),
            DMatrix::from_element(1, 1, t.damping),
        ),
        ElementParams::Field(f) => (
            DMatrix::from_element(1, 1, f.stiffness),
            DMatrix::from_element(1, 1, f.damping),
        ),
        ElementParams::ImpedanceNullspace(n) => (
            DMatrix::from_element(1, 1, n.null_stiffness),
            DMatrix::from_element(1, 1, n.null_damping),
        ),
        ElementParams::InertiaShaping(i) => (
            DMatrix::from_iterator(6, 6, i.impedance.stiffness.iter().copied()),
            DMatrix::from_iterator(6, 6, i.impedance.damping.iter().copied()),
        ),
    }
}

/// Copies an element's current gains into preallocated matrices of the shape [`gains_of`] gives.
pub(super) fn read_gains_into(p: &ElementParams, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
    match p {
        ElementParams::Cartesian(c) => {
            k.iter_mut()
                .zip(c.stiffness.iter())
                .for_each(|(o, v)| *o = *v);
            b.iter_mut()
                .zip(c.damping.iter())
                .for_each(|(o, v)| *o = *v);
        }
        ElementParams::InertiaShaping(i) => {
            k.iter_mut()
                .zip(i.impedance.stiffness.iter())
                .for_each(|(o, v)| *o = *v);
            b.iter_mut()
                .zip(i.impedance.damping.iter())
                .for_each(|(o, v)| *o = *v);
        }
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            k.copy_from(&j.stiffness);
            b.copy_from(&j.damping);
        }
        ElementParams::TwoFrame(t) => (k[(0, 0)], b[(0, 0)]) = (t.stiffness, t.damping),
        ElementParams::Field(f) => (k[(0, 0)], b[(0, 0)]) = (f.stiffness, f.damping),
        ElementParams::ImpedanceNullspace(n) => {
            (k[(0, 0)], b[(0, 0)]) = (n.null_stiffness, n.null_damping)
        }
    }
}

pub(super) fn write_interpolated(
    p: &mut ElementParams,
    from_k: &DMatrix<f64>,
    from_b: &DMatrix<f64>,
    to_k: &DMatrix<f64>,
    to_b: &DMatrix<f64>,
    s: f64,
) {
    // Use the element's own storage as the destination to keep the tick allocation-free.
    match p {
        ElementParams::Cartesian(c) => {
            c.stiffness
                .iter_mut()
                .zip(from_k.iter().zip(to_k.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
            c.damping
                .iter_mut()
                .zip(from_b.iter().zip(to_b.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
        }
        ElementParams::Joint(j) | ElementParams::NullspaceProjection(j) => {
            lerp_into(&mut j.stiffness, from_k, to_k, s);
            lerp_into(&mut j.damping, from_b, to_b, s);
        }
        ElementParams::InertiaShaping(i) => {
            i.impedance
                .stiffness
                .iter_mut()
                .zip(from_k.iter().zip(to_k.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
            i.impedance
                .damping
                .iter_mut()
                .zip(from_b.iter().zip(to_b.iter()))
                .for_each(|(o, (a, b))| *o = a + (b - a) * s);
        }
        ElementParams::TwoFrame(_)
        | ElementParams::Field(_)
        | ElementParams::ImpedanceNullspace(_) => {
            let k = from_k[(0, 0)] + (to_k[(0, 0)] - from_k[(0, 0)]) * s;
            let b = from_b[(0, 0)] + (to_b[(0, 0)] - from_b[(0, 0)]) * s;
            match p {
                ElementParams::TwoFrame(t) => (t.stiffness, t.damping) = (k, b),
                ElementParams::Field(f) => (f.stiffness, f.damping) = (k, b),
                ElementParams::ImpedanceNullspace(n) => (n.null_stiffness, n.null_damping) = (k, b),
                _ => {}
            }
        }
    }
}
