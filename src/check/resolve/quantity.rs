//! Reading quantities: units, dimension checks, and the scalar, vector, gain and word readers.

use super::{Resolver, quote_list};
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unit_mismatch::UnitMismatch;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::{Dim, parse_unit};
use crate::check::value::{Q, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::Expr;
use nalgebra::{DMatrix, DVector, Vector3};

impl Resolver<'_> {
    pub(super) fn unit_of(&mut self, u: &Option<Spanned<String>>) -> (f64, Dim) {
        match u {
            None => (1.0, Dim::NONE),
            Some(u) => match parse_unit(&u.node) {
                Ok(x) => x,
                Err(msg) => {
                    let d = UnitMismatch::UnknownUnit { message: &msg }.diag(u.span);
                    self.push(d);
                    (f64::NAN, Dim::NONE)
                }
            },
        }
    }

    pub(super) fn dim_error(&mut self, span: Span, expected: Dim, found: Dim, what: &str) {
        let d = if found.is_none() {
            UnitMismatch::NoUnit { what, expected }
        } else {
            UnitMismatch::Wrong {
                what,
                expected,
                found,
            }
        };
        self.push(d.diag(span));
    }

    pub(super) fn expected(&mut self, span: Span, what: &str, wanted: &str, v: &Value) {
        if matches!(v, Value::Bad) {
            return;
        }
        if let Value::Word(w) = v {
            let w = w.clone();
            self.unknown_name(&w, span);
            return;
        }
        let d = InvalidValue::Expected {
            what,
            wanted,
            found: &v.describe(),
        }
        .diag(span);
        self.push(d);
    }

    /// A scalar of dimension `dim`, in SI; errors are reported.
    pub fn scalar(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<f64> {
        let n0 = self.diags.len();
        let r = self.scalar_inner(e, dim, what);
        self.note_origin(e, n0);
        r
    }

    /// A scalar of dimension `dim`, in SI.
    pub(super) fn scalar_inner(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<f64> {
        let v = self.eval(e);
        match v {
            Value::Num(q) if q.dim == dim => Some(q.v),
            // Zero is zero in any unit.
            Value::Num(q) if q.v == 0.0 && q.dim.is_none() => Some(0.0),
            Value::Num(q) => {
                self.dim_error(e.span, dim, q.dim, what);
                None
            }
            other => {
                self.expected(e.span, what, &format!("a quantity in {dim}"), &other);
                None
            }
        }
    }

    /// A scalar that must be positive (`strict`) or at least zero.
    pub(crate) fn at_least(
        &mut self,
        e: &Spanned<Expr>,
        dim: Dim,
        what: &str,
        strict: bool,
    ) -> Option<f64> {
        let v = self.scalar(e, dim, what)?;
        if v > 0.0 || (!strict && v == 0.0) {
            return Some(v);
        }
        let want = if strict { "positive" } else { "zero or more" };
        let d = InvalidValue::Bound { what, want }.diag(e.span);
        self.push(d);
        None
    }

    pub(super) fn check_entries(
        &mut self,
        span: Span,
        v: &[Q],
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> bool {
        for (i, q) in v.iter().enumerate() {
            let want = dims(i);
            if q.dim != want && !(q.v == 0.0 && q.dim.is_none()) {
                self.dim_error(span, want, q.dim, &format!("{what} (entry {})", i + 1));
                return false;
            }
        }
        true
    }

    /// A 3-vector of dimension `dim`; errors are reported.
    pub fn vec3(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<Vector3<f64>> {
        let n0 = self.diags.len();
        let r = self.vec3_inner(e, dim, what);
        self.note_origin(e, n0);
        r
    }

    /// A 3-vector of dimension `dim`.
    pub(super) fn vec3_inner(
        &mut self,
        e: &Spanned<Expr>,
        dim: Dim,
        what: &str,
    ) -> Option<Vector3<f64>> {
        let v = self.eval(e);
        match v {
            Value::Vector(v) if v.len() == 3 => {
                if self.check_entries(e.span, &v, &|_| dim, what) {
                    Some(Value::as_vec3(&v))
                } else {
                    None
                }
            }
            Value::Vector(v) => {
                let d = WrongLength::Vec3 {
                    what,
                    found: v.len(),
                }
                .diag(e.span);
                self.push(d);
                None
            }
            other => {
                self.expected(e.span, what, &format!("a vector `[x, y, z] {dim}`"), &other);
                None
            }
        }
    }

    /// A vector of any length with entries of `dim`.
    pub(super) fn dvec(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<DVector<f64>> {
        let v = self.eval(e);
        match v {
            Value::Vector(v) => {
                if self.check_entries(e.span, &v, &|_| dim, what) {
                    Some(DVector::from_iterator(v.len(), v.iter().map(|q| q.v)))
                } else {
                    None
                }
            }
            other => {
                self.expected(e.span, what, &format!("a vector in {dim}"), &other);
                None
            }
        }
    }

    /// A gain matrix of size `n` (a scalar for all axes, a vector for the diagonal, or a full
    /// matrix), with `dims(i)` the unit of diagonal entry `i`.
    /// A gain matrix of size `n`; see [`Self::gain_inner`].
    pub(crate) fn gain(
        &mut self,
        e: &Spanned<Expr>,
        n: usize,
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> Option<DMatrix<f64>> {
        let n0 = self.diags.len();
        let r = self.gain_inner(e, n, dims, what);
        self.note_origin(e, n0);
        r
    }

    pub(super) fn gain_inner(
        &mut self,
        e: &Spanned<Expr>,
        n: usize,
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> Option<DMatrix<f64>> {
        let v = self.eval(e);
        let (size, data): (usize, Vec<Q>) = match v {
            Value::Num(q) => {
                if !self.check_entries(e.span, &[q], &|_| dims(0), what) {
                    return None;
                }
                return Some(DMatrix::from_diagonal_element(n, n, q.v));
            }
            Value::Vector(v) => {
                let k = v.len();
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    k * k
                ];
                for (i, q) in v.into_iter().enumerate() {
                    data[i * k + i] = q;
                }
                (k, data)
            }
            Value::Matrix(k, data) => (k, data),
            other => {
                self.expected(e.span, what, "a number, vector or matrix", &other);
                return None;
            }
        };
        if size != n {
            let d = WrongLength::Axes {
                what,
                n,
                found: size,
            }
            .diag(e.span);
            self.push(d);
            return None;
        }
        let diag: Vec<Q> = (0..n).map(|i| data[i * n + i]).collect();
        if !self.check_entries(e.span, &diag, dims, what) {
            return None;
        }
        Some(DMatrix::from_row_iterator(n, n, data.iter().map(|q| q.v)))
    }

    pub(crate) fn word(
        &mut self,
        e: &Spanned<Expr>,
        options: &[&str],
        what: &str,
    ) -> Option<String> {
        match &e.node {
            Expr::Name(n) if options.contains(&n.as_str()) => Some(n.clone()),
            _ => {
                let d = InvalidValue::Choice {
                    what,
                    options: &quote_list(options),
                }
                .diag(e.span);
                self.push(d);
                None
            }
        }
    }

    pub(crate) fn pose_ref(&mut self, e: &Spanned<Expr>, what: &str) -> Option<PoseRef> {
        match self.eval(e) {
            Value::Ref(r) => Some(r),
            Value::Pose(p) => Some(PoseRef {
                base: RefBase::Fixed(p),
                offset: Vector3::zeros(),
            }),
            other => {
                self.expected(
                    e.span,
                    what,
                    "a pose, `start`, `ELEMENT.reference` or one of these plus an offset",
                    &other,
                );
                None
            }
        }
    }

    pub(crate) fn joint_ref(
        &mut self,
        e: &Spanned<Expr>,
        n: usize,
        what: &str,
    ) -> Option<JointRef> {
        match self.eval(e) {
            Value::Ref(PoseRef {
                base: RefBase::Start,
                offset,
            }) if offset == Vector3::zeros() => Some(JointRef::Start),
            Value::Vector(v) => {
                if v.len() != n && n > 0 {
                    let d = WrongLength::JointAngles {
                        what,
                        n,
                        found: v.len(),
                    }
                    .diag(e.span);
                    self.push(d);
                    return None;
                }
                if !self.check_entries(e.span, &v, &|_| Dim::ANGLE, what) {
                    return None;
                }
                Some(JointRef::Fixed(DVector::from_iterator(
                    v.len(),
                    v.iter().map(|q| q.v),
                )))
            }
            other => {
                self.expected(e.span, what, "`start` or joint angles `[..] rad`", &other);
                None
            }
        }
    }
}
