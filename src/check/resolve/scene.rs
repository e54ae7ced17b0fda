//! Resolving the `scene`: objects such as cloth, tables and bars.

use super::Resolver;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};
use nalgebra::Vector3;

impl Resolver<'_> {
    pub(super) fn object(
        &mut self,
        o: &ast::SceneObjectDecl,
        span: Span,
        prev: &[SceneObject],
    ) -> SceneObject {
        let kind_name = o.kind.node.as_str();
        let owner = format!("{kind_name} `{}`", o.name.node);
        // `robot_contact on|off` is read here for every rigid kind; the kinds read the rest.
        let (contact, rest): (Vec<&ast::Property>, Vec<&ast::Property>) =
            o.props.iter().partition(|p| {
                p.name.node == "robot_contact" && kind_name != "cloth" && kind_name != "bar"
            });
        let mut robot_contact = true;
        for p in contact {
            if let Some(w) = self.word(&p.value, &["on", "off"], "robot_contact") {
                robot_contact = w == "on";
            }
        }
        let owned = ast::SceneObjectDecl {
            kind: o.kind.clone(),
            name: o.name.clone(),
            props: rest.into_iter().cloned().collect(),
        };
        let o = &owned;
        let kind = match kind_name {
            "table" => {
                let p = self.props(&o.props, &["at", "size"], &owner);
                let position = self
                    .require(&p, "at", &owner, o.name.span, "[0.75, 0, -0.2] m")
                    .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "table position"));
                let size = self
                    .require(&p, "size", &owner, o.name.span, "[0.6, 1.0, 0.05] m")
                    .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "table size"));
                ObjectKind::Table {
                    position: position.unwrap_or_default(),
                    size: size.unwrap_or_default(),
                }
            }
            "shoe" => self.shoe(o, &owner, prev),
            "cloth" => self.cloth(o, &owner),
            "bar" => self.bar(o, &owner, prev),
            "box" | "cylinder" | "plate" | "peg" => self.solid(o, &owner),
            other => {
                let d = UnknownName::ObjectKind { kind: other }.diag(o.kind.span);
                self.push(d);
                ObjectKind::Table {
                    position: Vector3::zeros(),
                    size: Vector3::zeros(),
                }
            }
        };
        SceneObject {
            name: o.name.clone(),
            kind,
            robot_contact,
            span,
        }
    }

    /// A shoe's properties: the table it stands `on`, where, and its size.
    fn shoe(&mut self, o: &ast::SceneObjectDecl, owner: &str, prev: &[SceneObject]) -> ObjectKind {
        let p = self.props(&o.props, &["on", "at", "length", "width", "height"], owner);
        let on = p.get("on").and_then(|x| self.object_of(&x.value));
        let top = on.and_then(|ObjectId(i)| match prev.get(i).map(|o| &o.kind) {
            Some(ObjectKind::Table { position, size }) => Some(position.z + size.z / 2.0),
            _ => None,
        });
        let position = match self.require(&p, "at", owner, o.name.span, "[0.78, 0] m") {
            Some(x) => match self.eval(&x.value) {
                Value::Vector(v) if v.len() == 2 && top.is_some() => {
                    if self.check_entries(x.value.span, &v, &|_| Dim::LENGTH, "shoe position") {
                        Vector3::new(v[0].v, v[1].v, top.unwrap_or(0.0))
                    } else {
                        Vector3::zeros()
                    }
                }
                _ => self
                    .vec3(&x.value, Dim::LENGTH, "shoe position")
                    .unwrap_or_default(),
            },
            None => Vector3::zeros(),
        };
        let len = |s: &mut Self, key: &str, default: f64| {
            p.get(key)
                .and_then(|x| s.at_least(&x.value, Dim::LENGTH, key, true))
                .unwrap_or(default)
        };
        ObjectKind::Shoe {
            on,
            position,
            length: len(self, "length", 0.28),
            width: len(self, "width", 0.10),
            height: len(self, "height", 0.08),
        }
    }

    /// A cloth's properties: where, its size, grid and mass.
    fn cloth(&mut self, o: &ast::SceneObjectDecl, owner: &str) -> ObjectKind {
        let p = self.props(&o.props, &["at", "size", "grid", "mass"], owner);
        let position = self
            .require(&p, "at", owner, o.name.span, "[0.7, 0, 0.05] m")
            .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "cloth position"))
            .unwrap_or_default();
        let size = self
            .require(&p, "size", owner, o.name.span, "[60, 20] cm")
            .and_then(|x| {
                self.dvec(&x.value, Dim::LENGTH, "cloth size")
                    .map(|v| (v, x.value.span))
            });
        let size = match size {
            Some((v, _)) if v.len() == 2 => [v[0], v[1]],
            Some((v, s)) => {
                let d = WrongLength::ClothSize { found: v.len() }.diag(s);
                self.push(d);
                [0.0; 2]
            }
            None => [0.0; 2],
        };
        let grid = match p.get("grid") {
            Some(x) => match self.dvec(&x.value, Dim::NONE, "cloth grid") {
                Some(v)
                    if v.len() == 2
                        && v.iter()
                            .all(|c| *c >= 2.0 && c.fract() == 0.0 && *c < 1000.0) =>
                {
                    [v[0] as usize, v[1] as usize]
                }
                Some(_) => {
                    let d = InvalidValue::ClothGrid.diag(x.value.span);
                    self.push(d);
                    [2, 2]
                }
                None => [2, 2],
            },
            None => [24, 8],
        };
        let mass = p
            .get("mass")
            .and_then(|x| self.at_least(&x.value, Dim::MASS, "cloth mass", true))
            .unwrap_or(0.1);
        ObjectKind::Cloth {
            position,
            size,
            grid,
            mass,
        }
    }

    /// A bar's properties: the arms it is held `between`, its mass and length, and `from` which phase.
    fn bar(&mut self, o: &ast::SceneObjectDecl, owner: &str, prev: &[SceneObject]) -> ObjectKind {
        let p = self.props(&o.props, &["between", "mass", "length", "from"], owner);
        if let Some(x) = p.get("from") {
            match &x.value.node {
                Expr::Name(n) => self
                    .bar_phases
                    .push((prev.len(), Spanned::new(n.clone(), x.value.span))),
                _ => {
                    let d = InvalidValue::FromPhase.diag(x.value.span);
                    self.push(d);
                }
            }
        }
        let mut between = [ArmId(0), ArmId(0)];
        if let Some(x) = self.require(&p, "between", owner, o.name.span, "[left, right]") {
            match self.eval(&x.value) {
                Value::List(items) if items.len() == 2 => {
                    for (k, it) in items.iter().enumerate() {
                        match it {
                            Value::Entity(Entity::Arm(a)) => between[k] = ArmId(*a),
                            other => {
                                let other = other.clone();
                                self.expected(x.value.span, "a bar joins", "two arms", &other)
                            }
                        }
                    }
                }
                other => self.expected(
                    x.value.span,
                    "a bar joins",
                    "two arms `[left, right]`",
                    &other,
                ),
            }
        }
        let mass = p
            .get("mass")
            .and_then(|x| self.at_least(&x.value, Dim::MASS, "bar mass", true))
            .unwrap_or(0.265);
        let length = p
            .get("length")
            .and_then(|x| self.at_least(&x.value, Dim::LENGTH, "bar length", true))
            .unwrap_or(0.27);
        ObjectKind::Bar {
            between,
            mass,
            length,
            attach_phase: None,
        }
    }

    /// A box, cylinder, plate or peg: where, its size, and (for the ones that can move) its
    /// mass; friction is 0.8 unless given.
    fn solid(&mut self, o: &ast::SceneObjectDecl, owner: &str) -> ObjectKind {
        let kind = o.kind.node.as_str();
        let allowed: &[&str] = match kind {
            "box" => &["at", "size", "mass", "friction"],
            "cylinder" => &["at", "radius", "height", "mass", "friction"],
            "plate" => &["at", "size", "hole", "radius", "friction"],
            _ => &["at", "radius", "length", "chamfer", "mass", "friction"],
        };
        let p = self.props(&o.props, allowed, owner);
        let span = o.name.span;
        let position = self
            .require(&p, "at", owner, span, "[0.5, 0, 0.1] m")
            .and_then(|x| self.vec3(&x.value, Dim::LENGTH, &format!("{kind} position")))
            .unwrap_or_default();
        let size = |s: &mut Self, example: &str| {
            s.require(&p, "size", owner, span, example)
                .and_then(|x| s.positive_vec3(&x.value, &format!("{kind} size")))
                .unwrap_or_default()
        };
        let length = |s: &mut Self, key: &str, example: &str| {
            s.require(&p, key, owner, span, example)
                .and_then(|x| s.at_least(&x.value, Dim::LENGTH, key, true))
                .unwrap_or(0.0)
        };
        let mass = |s: &mut Self| {
            p.get("mass")
                .and_then(|x| s.at_least(&x.value, Dim::MASS, &format!("{kind} mass"), true))
        };
        let friction = p
            .get("friction")
            .and_then(|x| self.at_least(&x.value, Dim::NONE, "friction", false))
            .unwrap_or(0.8);
        match kind {
            "box" => ObjectKind::Box {
                position,
                size: size(self, "[10, 10, 10] cm"),
                mass: mass(self),
                friction,
            },
            "cylinder" => ObjectKind::Cylinder {
                position,
                radius: length(self, "radius", "3 cm"),
                height: length(self, "height", "10 cm"),
                mass: mass(self),
                friction,
            },
            "plate" => {
                let size = size(self, "[20, 20, 2] cm");
                let radius = length(self, "radius", "1.2 cm");
                let hole = match self.require(&p, "hole", owner, span, "[0, 0] cm") {
                    Some(x) => match self.dvec(&x.value, Dim::LENGTH, "hole position") {
                        Some(v) if v.len() == 2 => {
                            let inside = v[0].abs() + radius < size.x / 2.0
                                && v[1].abs() + radius < size.y / 2.0;
                            if !inside {
                                let d = InvalidValue::Bound {
                                    what: "the hole",
                                    want: "inside the plate",
                                }
                                .diag(x.value.span);
                                self.push(d);
                            }
                            [v[0], v[1]]
                        }
                        Some(v) => {
                            let d = WrongLength::Axes {
                                what: "hole position",
                                n: 2,
                                found: v.len(),
                            }
                            .diag(x.value.span);
                            self.push(d);
                            [0.0; 2]
                        }
                        None => [0.0; 2],
                    },
                    None => [0.0; 2],
                };
                ObjectKind::Plate {
                    position,
                    size,
                    hole,
                    radius,
                    friction,
                }
            }
            _ => {
                let radius = length(self, "radius", "1 cm");
                let peg_length = length(self, "length", "8 cm");
                let chamfer = match p.get("chamfer") {
                    Some(x) => {
                        let c = self
                            .at_least(&x.value, Dim::LENGTH, "chamfer", false)
                            .unwrap_or(0.0);
                        if c >= radius.min(peg_length / 2.0) && radius > 0.0 {
                            let d = InvalidValue::Bound {
                                what: "a peg's chamfer",
                                want: "less than its radius and half its length",
                            }
                            .diag(x.value.span);
                            self.push(d);
                        }
                        c
                    }
                    None => 0.0,
                };
                ObjectKind::Peg {
                    position,
                    radius,
                    length: peg_length,
                    chamfer,
                    mass: mass(self).unwrap_or(0.1),
                    friction,
                }
            }
        }
    }

    /// A 3-vector of lengths, each positive.
    fn positive_vec3(&mut self, e: &Spanned<Expr>, what: &str) -> Option<Vector3<f64>> {
        let v = self.vec3(e, Dim::LENGTH, what)?;
        if v.iter().all(|x| *x > 0.0) {
            Some(v)
        } else {
            let d = InvalidValue::Bound {
                what,
                want: "positive in every entry",
            }
            .diag(e.span);
            self.push(d);
            None
        }
    }
}
