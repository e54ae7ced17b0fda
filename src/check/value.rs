//! Values of evaluated expressions: quantities with dimensions, vectors, matrices, rotations,
//! poses, references and names, plus the arithmetic between them.

use super::program::{Pose, PoseRef, RefBase};
use super::units::Dim;
use nalgebra::{UnitQuaternion, Vector3};

/// A number with its dimension, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Q {
    pub v: f64,
    pub dim: Dim,
}

/// A named thing of the script that a name can stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entity {
    Arm(usize),
    Element(usize),
    Object(usize),
    Probe(usize),
    Robot,
    /// An `input` item (a bool input evaluates to this; the others to a value).
    Input(usize),
}

impl Entity {
    pub fn describe(self) -> &'static str {
        match self {
            Entity::Arm(_) => "an arm",
            Entity::Element(_) => "an element",
            Entity::Object(_) => "a scene object",
            Entity::Probe(_) => "a probe",
            Entity::Robot => "the robot",
            Entity::Input(_) => "a bool input",
        }
    }
}

/// The value of an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Num(Q),
    /// A vector of numbers.
    Vector(Vec<Q>),
    /// A square matrix, row-major.
    Matrix(usize, Vec<Q>),
    /// A bracketed list that holds something other than numbers.
    List(Vec<Value>),
    Str(String),
    Rot(UnitQuaternion<f64>),
    Pose(Pose),
    Ref(PoseRef),
    /// A captured number, or a component of a captured position, plus `offset` (SI, in `dim`):
    /// known only at run time.
    Captured {
        read: crate::check::program::CaptureRead,
        offset: f64,
        dim: Dim,
    },
    /// A float input, or a coordinate of a pose input (SI, in `dim`): known only at run time.
    Input {
        read: crate::check::program::InputRead,
        dim: Dim,
    },
    /// A name that is not a constant (`reference`, `ground`, `time`...).
    Word(String),
    Entity(Entity),
    /// An error was already reported for this value.
    Bad,
}

impl Value {
    /// A short description for "expected X, found Y".
    pub fn describe(&self) -> String {
        match self {
            Value::Num(q) if q.dim.is_none() => "a number without a unit".into(),
            Value::Num(q) => format!("a quantity in {}", q.dim),
            Value::Vector(v) => format!("a vector of {} entries", v.len()),
            Value::Matrix(n, _) => format!("a {n}×{n} matrix"),
            Value::List(_) => "a list".into(),
            Value::Str(_) => "a string".into(),
            Value::Rot(_) => "a rotation".into(),
            Value::Pose(_) => "a pose".into(),
            Value::Ref(_) => "a reference".into(),
            Value::Captured { dim, .. } if dim.is_none() => "a captured number".into(),
            Value::Captured { dim, .. } => format!("a captured quantity in {dim}"),
            Value::Input { read, .. } if read.axis.is_none() => "a float input".into(),
            Value::Input { .. } => "a coordinate of a pose input".into(),
            Value::Word(w) => format!("the name `{w}`"),
            Value::Entity(e) => e.describe().into(),
            Value::Bad => "an invalid value".into(),
        }
    }

    /// A vector of three numbers in the base frame.
    pub fn as_vec3(v: &[Q]) -> Vector3<f64> {
        Vector3::new(v[0].v, v[1].v, v[2].v)
    }
}

/// Why an arithmetic operation failed.
pub enum ArithError {
    /// Adding or subtracting different dimensions.
    Units(Dim, Dim),
    /// Operands that cannot combine.
    Shapes(String, String),
}

fn same_dim(a: Dim, b: Dim) -> Result<(), ArithError> {
    if a == b {
        Ok(())
    } else {
        Err(ArithError::Units(a, b))
    }
}

fn zip_add(a: &[Q], b: &[Q], sign: f64) -> Result<Vec<Q>, ArithError> {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            // A zero entry without a unit adds to anything (as in `[0, 10 cm, 0]`).
            let dim = if x.dim.is_none() && x.v == 0.0 {
                y.dim
            } else if y.dim.is_none() && y.v == 0.0 {
                x.dim
            } else {
                same_dim(x.dim, y.dim)?;
                x.dim
            };
            Ok(Q {
                v: x.v + sign * y.v,
                dim,
            })
        })
        .collect()
}

/// `a + b` (`sign` = 1) or `a - b` (`sign` = -1).
pub fn add(a: &Value, b: &Value, sign: f64) -> Result<Value, ArithError> {
    Ok(match (a, b) {
        (Value::Num(x), Value::Num(y)) => {
            same_dim(x.dim, y.dim)?;
            Value::Num(Q {
                v: x.v + sign * y.v,
                dim: x.dim,
            })
        }
        (Value::Vector(x), Value::Vector(y)) if x.len() == y.len() => {
            Value::Vector(zip_add(x, y, sign)?)
        }
        (Value::Matrix(n, x), Value::Matrix(m, y)) if n == m => {
            Value::Matrix(*n, zip_add(x, y, sign)?)
        }
        (Value::Ref(r), Value::Vector(y)) if y.len() == 3 => {
            for q in y {
                if !(q.dim == Dim::LENGTH || q.dim.is_none() && q.v == 0.0) {
                    return Err(ArithError::Units(Dim::LENGTH, q.dim));
                }
            }
            Value::Ref(PoseRef {
                base: r.base.clone(),
                offset: r.offset + sign * Value::as_vec3(y),
            })
        }
        (Value::Captured { read, offset, dim }, Value::Num(y)) => {
            same_dim(*dim, y.dim)?;
            Value::Captured {
                read: *read,
                offset: offset + sign * y.v,
                dim: *dim,
            }
        }
        (Value::Num(y), Value::Captured { read, offset, dim }) if sign > 0.0 => {
            same_dim(*dim, y.dim)?;
            Value::Captured {
                read: *read,
                offset: offset + y.v,
                dim: *dim,
            }
        }
        (Value::Pose(p), Value::Vector(y)) if y.len() == 3 => {
            for q in y {
                if !(q.dim == Dim::LENGTH || q.dim.is_none() && q.v == 0.0) {
                    return Err(ArithError::Units(Dim::LENGTH, q.dim));
                }
            }
            Value::Ref(PoseRef {
                base: RefBase::Fixed(p.clone()),
                offset: sign * Value::as_vec3(y),
            })
        }
        _ => return Err(ArithError::Shapes(a.describe(), b.describe())),
    })
}

fn scale_all(v: &[Q], s: Q, div: bool) -> Vec<Q> {
    v.iter()
        .map(|x| {
            if div {
                Q {
                    v: x.v / s.v,
                    dim: x.dim.times(s.dim.inv()),
                }
            } else {
                Q {
                    v: x.v * s.v,
                    dim: x.dim.times(s.dim),
                }
            }
        })
        .collect()
}

/// `a * b` or `a / b` (`div`).
pub fn mul(a: &Value, b: &Value, div: bool) -> Result<Value, ArithError> {
    Ok(match (a, b) {
        (Value::Num(x), Value::Num(y)) => Value::Num(if div {
            Q {
                v: x.v / y.v,
                dim: x.dim.times(y.dim.inv()),
            }
        } else {
            Q {
                v: x.v * y.v,
                dim: x.dim.times(y.dim),
            }
        }),
        (Value::Vector(v), Value::Num(s)) => Value::Vector(scale_all(v, *s, div)),
        (Value::Matrix(n, v), Value::Num(s)) => Value::Matrix(*n, scale_all(v, *s, div)),
        (Value::Num(s), Value::Vector(v)) if !div => Value::Vector(scale_all(v, *s, false)),
        (Value::Num(s), Value::Matrix(n, v)) if !div => Value::Matrix(*n, scale_all(v, *s, false)),
        _ => return Err(ArithError::Shapes(a.describe(), b.describe())),
    })
}

/// `-a`.
pub fn neg(a: &Value) -> Option<Value> {
    let flip = |v: &[Q]| {
        v.iter()
            .map(|q| Q {
                v: -q.v,
                dim: q.dim,
            })
            .collect()
    };
    Some(match a {
        Value::Num(q) => Value::Num(Q {
            v: -q.v,
            dim: q.dim,
        }),
        Value::Vector(v) => Value::Vector(flip(v)),
        Value::Matrix(n, v) => Value::Matrix(*n, flip(v)),
        Value::Bad => Value::Bad,
        _ => return None,
    })
}
