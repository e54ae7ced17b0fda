//! Evaluating expressions: arithmetic, members, matrix rows and built-in calls.

use super::Resolver;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unit_mismatch::UnitMismatch;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{self, ArithError, Entity, Q, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};
use nalgebra::{UnitQuaternion, Vector3};

/// The value functions `call` knows (`diag(...)`, `pose(...)`, ...); any other call is an
/// unknown function (or a probe function, resolved as a probe).
pub const FUNCTIONS: &[&str] = &[
    "diag",
    "matrix",
    "quat_xyzw",
    "rpy",
    "pose",
    "sqrt",
    "identity",
];

impl Resolver<'_> {
    pub(super) fn arith_error(&mut self, e: ArithError, span: Span, op: &str) {
        let d = match e {
            ArithError::Units(a, b) => UnitMismatch::Arith { op, a, b }.diag(span),
            ArithError::Shapes(a, b) => InvalidValue::Shapes { op, a: &a, b: &b }.diag(span),
        };
        self.push(d);
    }

    /// Evaluates an expression; errors are reported and give [`Value::Bad`].
    pub fn eval(&mut self, e: &Spanned<Expr>) -> Value {
        match &e.node {
            Expr::Error => Value::Bad,
            Expr::Number { value, unit } => {
                let (s, dim) = self.unit_of(unit);
                Value::Num(Q { v: value * s, dim })
            }
            Expr::Vector { items, unit } => self.vector(items, unit, e.span),
            Expr::Str(s) => Value::Str(s.clone()),
            Expr::Name(n) => {
                if let Some((v, _)) = self.lets.get(n) {
                    return v.clone();
                }
                if let Some((ent, _)) = self.names.get(n) {
                    let ent = *ent;
                    return self.input_value(ent).unwrap_or(Value::Entity(ent));
                }
                if let Some(v) = self.capture_value(n) {
                    return v;
                }
                if n == "start" {
                    return Value::Ref(PoseRef {
                        base: RefBase::Start,
                        offset: Vector3::zeros(),
                    });
                }
                Value::Word(n.clone())
            }
            Expr::Neg(inner) => {
                let v = self.eval(inner);
                match value::neg(&v) {
                    Some(v) => v,
                    None => {
                        let d = InvalidValue::Negate {
                            found: &v.describe(),
                        }
                        .diag(e.span);
                        self.push(d);
                        Value::Bad
                    }
                }
            }
            Expr::Binary { op, lhs, rhs } => {
                let a = self.eval(lhs);
                let b = self.eval(rhs);
                if matches!(a, Value::Bad) || matches!(b, Value::Bad) {
                    return Value::Bad;
                }
                for (v, s) in [(&a, lhs.span), (&b, rhs.span)] {
                    if let Value::Word(w) = v {
                        let w = w.clone();
                        self.unknown_name(&w, s);
                        return Value::Bad;
                    }
                }
                if let Some(v) = self.input_arith(*op, (&a, &b), (lhs.span, rhs.span)) {
                    return v;
                }
                let r = match op {
                    ast::BinOp::Add => value::add(&a, &b, 1.0),
                    ast::BinOp::Sub => value::add(&a, &b, -1.0),
                    ast::BinOp::Mul => value::mul(&a, &b, false),
                    ast::BinOp::Div => value::mul(&a, &b, true),
                };
                match r {
                    Ok(v) => v,
                    Err(err) => {
                        let verb = match op {
                            ast::BinOp::Add => "add",
                            ast::BinOp::Sub => "subtract",
                            ast::BinOp::Mul => "multiply",
                            ast::BinOp::Div => "divide",
                        };
                        self.arith_error(err, e.span, verb);
                        Value::Bad
                    }
                }
            }
            Expr::Member { base, name, args } => self.member(base, name, args.as_deref(), e.span),
            Expr::Call { callee, args, unit } => {
                let v = self.call(callee, args, e.span);
                if unit.is_none() || matches!(v, Value::Bad) {
                    return v;
                }
                let (scale, dim) = self.unit_of(unit);
                let already = match &v {
                    Value::Num(q) => !q.dim.is_none(),
                    Value::Vector(x) | Value::Matrix(_, x) => x.iter().any(|q| !q.dim.is_none()),
                    _ => false,
                };
                if already {
                    let d = UnitMismatch::ValuesAndCall.diag(e.span);
                    self.push(d);
                    return Value::Bad;
                }
                match value::mul(&v, &Value::Num(Q { v: scale, dim }), false) {
                    Ok(x) => x,
                    Err(_) => {
                        let d = InvalidValue::UnitOn {
                            found: &v.describe(),
                        }
                        .diag(e.span);
                        self.push(d);
                        Value::Bad
                    }
                }
            }
        }
    }

    /// `[a, b, c] UNIT`: a vector of numbers, a square matrix written row by row, or a list.
    fn vector(
        &mut self,
        items: &[Spanned<Expr>],
        unit: &Option<Spanned<String>>,
        span: Span,
    ) -> Value {
        let (s, udim) = self.unit_of(unit);
        let vals: Vec<Value> = items.iter().map(|i| self.eval(i)).collect();
        if vals.iter().any(|v| matches!(v, Value::Bad)) {
            return Value::Bad;
        }
        if vals.iter().all(|v| matches!(v, Value::Num(_))) {
            let mut out = Vec::with_capacity(vals.len());
            for (v, item) in vals.iter().zip(items) {
                if let Value::Num(q) = v {
                    if unit.is_some() && !q.dim.is_none() {
                        let d = UnitMismatch::EntryAndVector.diag(item.span);
                        self.push(d);
                        return Value::Bad;
                    }
                    out.push(Q {
                        v: q.v * s,
                        dim: q.dim.times(udim),
                    });
                }
            }
            Value::Vector(out)
        } else if unit.is_some() {
            let d = InvalidValue::UnitOnList.diag(span);
            self.push(d);
            Value::Bad
        } else if vals
            .iter()
            .all(|v| matches!(v, Value::Vector(r) if r.len() == vals.len()))
        {
            // `[[..], [..]]` with as many rows as columns: a matrix given row by row.
            self.matrix_rows(&vals, span)
        } else {
            Value::List(vals)
        }
    }

    /// `base.name` or `base.name(args)`: an element's `.reference` or a cloth's `.corner(N)`.
    fn member(
        &mut self,
        base: &Spanned<Expr>,
        name: &ast::Name,
        args: Option<&[Spanned<Expr>]>,
        span: Span,
    ) -> Value {
        let b = self.eval(base);
        if let (Value::Ref(r), None) = (&b, args)
            && let Some(v) = self
                .capture_member(r, &name.node)
                .or_else(|| self.input_member(r, &name.node))
        {
            return v;
        }
        match (&b, name.node.as_str(), args) {
            (Value::Entity(Entity::Element(i)), "reference", None) => {
                let kind = self.element_kinds.get(*i).map_or("", String::as_str);
                if kind != "cartesian" {
                    let d = InvalidValue::NotCartesianReference { kind }.diag(span);
                    self.push(d);
                    return Value::Bad;
                }
                Value::Ref(PoseRef {
                    base: RefBase::Element(ElementId(*i)),
                    offset: Vector3::zeros(),
                })
            }
            (Value::Entity(Entity::Object(i)), "corner" | "point", Some(a)) => {
                let idx = a
                    .first()
                    .and_then(|x| self.count(x, "a corner index"))
                    .unwrap_or(0);
                let kind = self.object_kinds.get(*i).copied().unwrap_or("cloth");
                if kind != "cloth" || idx > 3 || a.len() != 1 {
                    let d = InvalidValue::Corner { kind }.diag(span);
                    self.push(d);
                    return Value::Bad;
                }
                Value::Ref(PoseRef {
                    base: RefBase::ObjectPoint {
                        object: ObjectId(*i),
                        index: idx,
                    },
                    offset: Vector3::zeros(),
                })
            }
            (Value::Bad, _, _) => Value::Bad,
            (Value::Word(w), _, _) => {
                let w = w.clone();
                self.unknown_name(&w, base.span);
                Value::Bad
            }
            _ => {
                let d = InvalidValue::Member {
                    found: &b.describe(),
                    member: &name.node,
                }
                .diag(name.span);
                self.push(d);
                Value::Bad
            }
        }
    }

    /// When `e` names a constant, points the diagnostics added since `n0` at its definition too.
    pub(super) fn note_origin(&mut self, e: &Spanned<Expr>, n0: usize) {
        let Expr::Name(n) = &e.node else { return };
        let Some((_, def)) = self.lets.get(n) else {
            return;
        };
        let def = *def;
        for d in self.diags.iter_mut().skip(n0) {
            if d.labels.iter().all(|l| l.span != def) {
                d.labels.push(crate::diagnostics::Label {
                    span: def,
                    message: format!("`{n}` is defined here"),
                });
            }
        }
    }

    /// Evaluates `e` without keeping its diagnostics (they come again when it is evaluated for real).
    pub(super) fn peek(&mut self, e: &Spanned<Expr>) -> Value {
        let n = self.diags.len();
        let v = self.eval(e);
        self.diags.truncate(n);
        v
    }

    pub(super) fn matrix_rows(&mut self, rows: &[Value], span: Span) -> Value {
        let n = rows.len();
        let mut data = Vec::with_capacity(n * n);
        for r in rows {
            if let Value::Vector(v) = r {
                if v.len() != n {
                    let d = WrongLength::MatrixRow { n, found: v.len() }.diag(span);
                    self.push(d);
                    return Value::Bad;
                }
                data.extend_from_slice(v);
            }
        }
        Value::Matrix(n, data)
    }

    pub(super) fn count(&mut self, e: &Spanned<Expr>, what: &str) -> Option<usize> {
        let v = self.scalar(e, Dim::NONE, what)?;
        if v >= 0.0 && v.fract() == 0.0 && v < 1e6 {
            Some(v as usize)
        } else {
            let d = InvalidValue::Count { what }.diag(e.span);
            self.push(d);
            None
        }
    }

    pub(super) fn call(&mut self, callee: &ast::Name, args: &[Spanned<Expr>], span: Span) -> Value {
        match callee.node.as_str() {
            "diag" => {
                let mut entries = Vec::new();
                for a in args {
                    match self.eval(a) {
                        Value::Num(q) => entries.push(q),
                        Value::Vector(v) => entries.extend(v),
                        Value::Bad => return Value::Bad,
                        other => {
                            let d = InvalidValue::DiagArg {
                                found: &other.describe(),
                            }
                            .diag(a.span);
                            self.push(d);
                            return Value::Bad;
                        }
                    }
                }
                let n = entries.len();
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    n * n
                ];
                for (i, q) in entries.into_iter().enumerate() {
                    data[i * n + i] = q;
                }
                Value::Matrix(n, data)
            }
            "matrix" => {
                let rows: Vec<Value> = args.iter().map(|a| self.eval(a)).collect();
                if rows.iter().any(|r| matches!(r, Value::Bad)) {
                    return Value::Bad;
                }
                if let Some((r, a)) = rows
                    .iter()
                    .zip(args)
                    .find(|(r, _)| !matches!(r, Value::Vector(_)))
                {
                    let d = InvalidValue::MatrixRow {
                        found: &r.describe(),
                    }
                    .diag(a.span);
                    self.push(d);
                    return Value::Bad;
                }
                self.matrix_rows(&rows, span)
            }
            "quat_xyzw" => {
                let v = self.numbers(args, 4, Dim::NONE, "quat_xyzw(x, y, z, w)", span);
                let Some(v) = v else { return Value::Bad };
                let q = nalgebra::Quaternion::new(v[3], v[0], v[1], v[2]);
                if q.norm() < 1e-9 {
                    let d = InvalidValue::ZeroQuaternion.diag(span);
                    self.push(d);
                    return Value::Bad;
                }
                Value::Rot(UnitQuaternion::from_quaternion(q))
            }
            "rpy" => {
                let v = self.numbers(args, 3, Dim::ANGLE, "rpy(roll, pitch, yaw)", span);
                let Some(v) = v else { return Value::Bad };
                Value::Rot(UnitQuaternion::from_euler_angles(v[0], v[1], v[2]))
            }
            "pose" => {
                if args.len() != 2 {
                    let d = WrongLength::PoseArgs { found: args.len() }.diag(span);
                    self.push(d);
                    return Value::Bad;
                }
                let p = self.vec3(&args[0], Dim::LENGTH, "a position");
                let r = match self.eval(&args[1]) {
                    Value::Rot(r) => Some(r),
                    Value::Bad => None,
                    other => {
                        let d = InvalidValue::Rotation {
                            found: &other.describe(),
                        }
                        .diag(args[1].span);
                        self.push(d);
                        None
                    }
                };
                match (p, r) {
                    (Some(position), Some(orientation)) => Value::Pose(Pose {
                        position,
                        orientation,
                    }),
                    _ => Value::Bad,
                }
            }
            "sqrt" => {
                let [a] = args else {
                    let d = WrongLength::SqrtArgs.diag(span);
                    self.push(d);
                    return Value::Bad;
                };
                match self.eval(a) {
                    Value::Num(q) if q.dim.is_none() && q.v >= 0.0 => Value::Num(Q {
                        v: q.v.sqrt(),
                        dim: Dim::NONE,
                    }),
                    Value::Bad => Value::Bad,
                    other => {
                        let d = InvalidValue::SqrtArg {
                            found: &other.describe(),
                        }
                        .diag(a.span);
                        self.push(d);
                        Value::Bad
                    }
                }
            }
            "identity" => {
                let Some(n) = args.first().and_then(|a| self.count(a, "the size")) else {
                    return Value::Bad;
                };
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    n * n
                ];
                for i in 0..n {
                    data[i * n + i].v = 1.0;
                }
                Value::Matrix(n, data)
            }
            _ => {
                let d = UnknownName::Function { name: &callee.node }.diag(callee.span);
                self.push(d);
                Value::Bad
            }
        }
    }

    pub(super) fn numbers(
        &mut self,
        args: &[Spanned<Expr>],
        n: usize,
        dim: Dim,
        shape: &str,
        span: Span,
    ) -> Option<Vec<f64>> {
        if args.len() != n {
            let d = WrongLength::Args {
                n,
                found: args.len(),
                shape,
            }
            .diag(span);
            self.push(d);
            return None;
        }
        let mut out = Vec::with_capacity(n);
        for a in args {
            out.push(self.scalar(a, dim, "this argument")?);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::FUNCTIONS;

    #[test]
    fn every_listed_function_is_known() {
        for f in FUNCTIONS {
            let r = crate::check::check(&format!("let x = {f}()\n"));
            let unknown: Vec<_> = r
                .diagnostics
                .iter()
                .filter(|d| d.message.contains("unknown function"))
                .collect();
            assert!(unknown.is_empty(), "{f}: {unknown:#?}");
        }
        let r = crate::check::check("let x = nonesuch()\n");
        assert!(
            r.diagnostics
                .iter()
                .any(|d| d.message.contains("unknown function")),
            "{:#?}",
            r.diagnostics
        );
    }
}
