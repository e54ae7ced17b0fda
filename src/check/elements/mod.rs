//! Element kinds on the check side: one module per kind declares its keyword, its properties
//! (the type and unit of each value), how it resolves, and what statements and lints see of it
//! (its gains for `retune`, its reference for `move` and `oscillate`, its stability inputs).
//!
//! Properties are read through [`ElementCx`]: an unknown, duplicated or missing required
//! property is reported once, by the reader, against the kind's [`ElementDef::PROPS`] table.
//! The list of kinds in `src/kinds.rs` (which also states the rule between check and control
//! types) expands here into the kind modules, [`ElementKind`](crate::check::program::ElementKind),
//! its dispatch, the keyword list of the help text and [`KEYWORDS`] (which a test holds
//! `docs/language.md` to).

pub mod lower;

use crate::check::lints;
use crate::check::program::{ArmId, DampingMode, JointRef, LimitKind, PoseRef, Saturation};
use crate::check::resolve::Resolver;
use crate::check::units::Dim;
use crate::span::Span;
use crate::syntax::ast::{self, Property};
use nalgebra::{DMatrix, Matrix6};
use std::collections::HashMap;

/// One property a kind accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Prop {
    pub name: &'static str,
    /// What the value is (`6×6 gain`, `joint vector`, `number`, `3-vector`, `word`, …).
    pub ty: &'static str,
    /// Its unit (empty for none).
    pub unit: &'static str,
    /// For a required property, the example the "missing" message suggests.
    pub required: Option<&'static str>,
}

impl Prop {
    pub const fn optional(name: &'static str, ty: &'static str, unit: &'static str) -> Prop {
        Prop {
            name,
            ty,
            unit,
            required: None,
        }
    }

    pub const fn required(
        name: &'static str,
        ty: &'static str,
        unit: &'static str,
        example: &'static str,
    ) -> Prop {
        Prop {
            name,
            ty,
            unit,
            required: Some(example),
        }
    }
}

/// What `retune` may change on an element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainKind {
    /// 6×6 Cartesian stiffness and damping.
    Cartesian,
    /// n×n joint stiffness and damping.
    Joint(usize),
    /// One stiffness and one damping.
    Scalar,
    /// A force element's target force (N) and admittance (m/(s·N)), each one value: the
    /// first and second of the [`Gains`](crate::check::program::Gains) pair.
    Force,
    /// Nothing to retune: the message and label of the error say why.
    None(&'static str, &'static str),
}

/// The reference an element follows: what `move` and `oscillate` act on and the reference lints read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference<'a> {
    /// A Cartesian pose.
    Pose(&'a PoseRef),
    /// Joint positions.
    Joint(&'a JointRef),
    /// No reference of its own.
    None,
}

/// What the stability lint (`imp::near-unstable`) checks of an element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stability<'a> {
    /// Each axis of a 6×6 diagonal against the tip's mass and inertia.
    Cartesian {
        arm: ArmId,
        stiffness: &'a Matrix6<f64>,
        damping: &'a Matrix6<f64>,
    },
    /// Each joint against its inertia.
    Joints {
        arm: ArmId,
        stiffness: &'a DMatrix<f64>,
        damping: &'a DMatrix<f64>,
    },
    /// One axis: `stiffness` and `damping` against `mass_fraction` of the tip mass.
    Axis {
        arm: ArmId,
        axis: &'static str,
        stiffness: f64,
        damping: f64,
        mass_fraction: f64,
    },
    /// The lint does not apply; the text says why.
    NotApplicable(&'static str),
}

/// How an element holds its arm: where the bar-fit lint (`imp::bar-misfit`) takes the tip to
/// settle, what task the nullspace lint (`imp::no-nullspace`) names, and what the editor's
/// k_net hover sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hold<'a> {
    /// It holds the tip at its pose reference with this 6×6 stiffness: it places the tip (the
    /// stiffest one on an arm wins), it is the arm's task, and its stiffness is Kx.
    Tip {
        arm: ArmId,
        stiffness: &'a Matrix6<f64>,
    },
    /// It holds the joints at its joint reference with this n×n stiffness: it places the tip
    /// when no `Tip` element is on, and its stiffness is part of Kq.
    Joints {
        arm: ArmId,
        stiffness: &'a DMatrix<f64>,
    },
    /// It acts in the nullspace of its arm's task: it does not move the tip.
    Nullspace { arm: ArmId },
    /// It pushes the tip but holds it nowhere (springs between frames, walls, fields,
    /// wrenches, inertia shaping).
    Nowhere,
}

/// One element kind of the check side.
pub trait ElementDef: Sized {
    /// The keyword that introduces it in a script.
    const KEYWORD: &'static str;
    /// Every property it accepts, in the order the help text lists them.
    const PROPS: &'static [Prop];
    /// The kinds of `limit … on ELEMENT` its law applies (compile lowers exactly these).
    const LIMITS: &'static [LimitKind] = &[];
    /// Builds the element from its item; its properties are already read (see [`ElementCx`]).
    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation);
    /// The arm it acts on (the first one for a spring between two frames).
    fn arm(&self) -> Option<ArmId>;
    fn gains(&self) -> GainKind;
    fn reference(&self) -> Reference<'_>;
    fn stability(&self) -> Stability<'_>;
    /// How it holds its arm (no default: each kind says).
    fn hold(&self) -> Hold<'_>;
    /// Lowers it for the controller (`name` and `sat` are the element's); an error stops it.
    fn lower(
        &self,
        name: &str,
        sat: &Saturation,
        cx: &mut dyn lower::LowerCx,
    ) -> Result<lower::Lowered, String>;
}

/// One element item being resolved: the resolver, the item, and its properties read against
/// the kind's table.
pub struct ElementCx<'r, 'a, 'e> {
    pub r: &'r mut Resolver<'a>,
    pub item: &'e ast::ElementItem,
    /// The element's index in the program.
    pub idx: usize,
    /// `KIND element `NAME``, as messages name it.
    pub owner: String,
    props: HashMap<&'e str, &'e Property>,
}

impl<'r, 'a, 'e> ElementCx<'r, 'a, 'e> {
    /// Reads `item`'s properties against `table`: reports unknown and duplicated properties,
    /// then each missing required one (at the element's name), once.
    pub fn new(
        r: &'r mut Resolver<'a>,
        item: &'e ast::ElementItem,
        idx: usize,
        table: &[Prop],
    ) -> Self {
        let owner = format!("{} element `{}`", item.kind.node, item.name.node);
        let names: Vec<&str> = table.iter().map(|p| p.name).collect();
        let props = r.props(&item.props, &names, &owner);
        for p in table {
            if let Some(example) = p.required {
                r.require(&props, p.name, &owner, item.name.span, example);
            }
        }
        ElementCx {
            r,
            item,
            idx,
            owner,
            props,
        }
    }

    /// A property's value as written, if given.
    pub fn get(&self, name: &str) -> Option<&'e Property> {
        self.props.get(name).copied()
    }

    /// The properties as a map, for the resolver's shared readers (saturation, damping mode).
    pub fn props(&self) -> &HashMap<&'e str, &'e Property> {
        &self.props
    }

    /// The arm of `KIND(ARM)`, reporting a missing one.
    pub fn arm(&mut self) -> ArmId {
        match self.item.args.first() {
            Some(a) => self.r.arm_of(a).unwrap_or(ArmId(0)),
            None => {
                let kind = &self.item.kind.node;
                let d = lints::missing_property::MissingProperty::Arm {
                    owner: &self.owner,
                    kind,
                }
                .diag(self.item.kind.span);
                self.r.diags.push(d);
                ArmId(0)
            }
        }
    }

    /// The span of the element's name (where missing properties are reported).
    pub fn name_span(&self) -> Span {
        self.item.name.span
    }

    /// The element's `saturation` (max_force, max_torque).
    pub fn saturation(&mut self) -> Saturation {
        let props = self.props.clone();
        self.r.saturation(&props, self.idx)
    }

    /// The element's `relative` damping mode.
    pub fn damping_mode(&mut self) -> DampingMode {
        let props = self.props.clone();
        self.r.damping_mode(&props)
    }
}

/// The one stiffness and damping (N/m, Ns/m) of a spring, wall or field, named `what` in
/// messages, linted; zero when not given.
fn read_scalar_gains(cx: &mut ElementCx<'_, '_, '_>, what: [&str; 2]) -> (f64, f64) {
    let idx = cx.idx;
    let k = cx.get("stiffness").and_then(|x| {
        cx.r.spans.stiffness.insert(idx, x.value.span);
        cx.r.scalar(&x.value, Dim::LIN_STIFFNESS, what[0])
            .map(|v| (v, x.value.span))
    });
    let b = cx.get("damping").and_then(|x| {
        cx.r.scalar(&x.value, Dim::LIN_DAMPING, what[1])
            .map(|v| (v, x.value.span))
    });
    cx.r.scalar_gains(k, b);
    (k.map(|x| x.0).unwrap_or(0.0), b.map(|x| x.0).unwrap_or(0.0))
}

/// `` `a`, `b` and `c` ``.
fn and_list(words: &[&str]) -> String {
    let quoted: Vec<String> = words.iter().map(|w| format!("`{w}`")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => quoted.concat(),
    }
}

// ---------------------------------------------------------------------------------------------
// The registry

macro_rules! element_kinds {
    ($( $m:ident: $V:ident($T:ty); )+) => {
        $( mod $m; pub use $m::*; )+

        /// The kinds of element, one per keyword (see `check/elements`). Sizes differ a lot;
        /// programs are built once, so no boxing.
        #[allow(clippy::large_enum_variant)]
        #[derive(Clone, Debug, PartialEq)]
        pub enum ElementKind {
            $( $V($T), )+
        }

        /// Every element keyword, in registry order.
        pub const KEYWORDS: &[&str] = &[$( <$T as ElementDef>::KEYWORD, )+];

        /// Every kind's keyword and property table, in registry order (for help and docs).
        pub const TABLES: &[(&str, &[Prop])] =
            &[$( (<$T as ElementDef>::KEYWORD, <$T as ElementDef>::PROPS), )+];

        impl ElementKind {
            /// The keyword of this element's kind.
            pub fn keyword(&self) -> &'static str {
                match self {
                    $( ElementKind::$V(_) => <$T as ElementDef>::KEYWORD, )+
                }
            }

            /// The kinds of `limit … on ELEMENT` this element takes.
            pub fn limits(&self) -> &'static [LimitKind] {
                match self {
                    $( ElementKind::$V(_) => <$T as ElementDef>::LIMITS, )+
                }
            }

            pub fn arm(&self) -> Option<ArmId> {
                match self {
                    $( ElementKind::$V(k) => k.arm(), )+
                }
            }

            pub fn gains(&self) -> GainKind {
                match self {
                    $( ElementKind::$V(k) => k.gains(), )+
                }
            }

            pub fn reference(&self) -> Reference<'_> {
                match self {
                    $( ElementKind::$V(k) => k.reference(), )+
                }
            }

            pub fn stability(&self) -> Stability<'_> {
                match self {
                    $( ElementKind::$V(k) => k.stability(), )+
                }
            }

            pub fn hold(&self) -> Hold<'_> {
                match self {
                    $( ElementKind::$V(k) => k.hold(), )+
                }
            }

            pub fn lower(
                &self,
                name: &str,
                sat: &Saturation,
                cx: &mut dyn lower::LowerCx,
            ) -> Result<lower::Lowered, String> {
                match self {
                    $( ElementKind::$V(k) => k.lower(name, sat, cx), )+
                }
            }
        }

        /// Resolves an element item of any registered kind; `None` for an unknown keyword.
        pub fn resolve(
            r: &mut Resolver<'_>,
            item: &ast::ElementItem,
            idx: usize,
        ) -> Option<(ElementKind, Saturation)> {
            $(
                if item.kind.node == <$T as ElementDef>::KEYWORD {
                    let mut cx = ElementCx::new(r, item, idx, <$T as ElementDef>::PROPS);
                    let (k, s) = <$T as ElementDef>::resolve(&mut cx);
                    return Some((ElementKind::$V(k), s));
                }
            )+
            None
        }
    };
}

/// The help text of an unknown element keyword.
pub fn kinds_help() -> String {
    format!("element kinds are {}", and_list(KEYWORDS))
}

// The kinds, listed in src/kinds.rs.
crate::kinds::check_kinds!(element_kinds);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn help_lists_every_kind() {
        assert_eq!(and_list(&["a", "b", "c"]), "`a`, `b` and `c`");
        assert_eq!(
            kinds_help(),
            format!("element kinds are {}", and_list(KEYWORDS))
        );
        for kw in KEYWORDS {
            assert!(kinds_help().contains(&format!("`{kw}`")));
        }
    }

    #[test]
    fn docs_language_documents_every_kind_and_property() {
        let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/language.md"))
            .expect("docs/language.md");
        for (kw, props) in TABLES {
            assert!(
                doc.contains(&format!("{kw}(")),
                "docs/language.md does not show the `{kw}` element"
            );
            for p in *props {
                assert!(
                    doc.contains(&format!("`{}`", p.name)) || doc.contains(&format!("{} ", p.name)),
                    "docs/language.md does not document `{}` of `{kw}`",
                    p.name
                );
            }
        }
    }
}
