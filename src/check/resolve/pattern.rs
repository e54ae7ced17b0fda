//! Resolving `spiral` and `lissajous`: sizes, turns, times and frequencies in their units, the
//! plane by its two axes, and one pattern per Cartesian target.

use super::Resolver;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::{Action, Element, Pattern};
use crate::check::units::Dim;
use crate::span::Spanned;
use crate::syntax::ast::{self, Expr};
use nalgebra::Vector3;

impl Resolver<'_> {
    /// The actions of a `spiral` or `lissajous` statement (none for any other).
    pub(super) fn pattern_stmt(&mut self, s: &ast::Stmt, elements: &[Element]) -> Vec<Action> {
        match s {
            ast::Stmt::Spiral {
                targets,
                radius,
                turns,
                over,
                plane,
            } => {
                let p = self.spiral(radius, turns, over, plane);
                self.pattern_targets(targets, p, elements)
            }
            ast::Stmt::Lissajous {
                targets,
                amplitude,
                frequency,
                plane,
            } => {
                let p = self.lissajous(amplitude, frequency, plane);
                self.pattern_targets(targets, p, elements)
            }
            _ => Vec::new(),
        }
    }

    /// `spiral ... radius R turns N over T in plane P`.
    fn spiral(
        &mut self,
        radius: &Spanned<Expr>,
        turns: &Spanned<Expr>,
        over: &Spanned<Expr>,
        plane: &ast::Name,
    ) -> Option<Pattern> {
        let r = self.positive(radius, Dim::LENGTH, "spiral radius");
        let n = self.positive(turns, Dim::NONE, "number of turns");
        let d = self.positive(over, Dim::TIME, "spiral time");
        let (u, v) = self.plane(plane)?;
        Some(Pattern::Spiral {
            radius: r?,
            turns: n?,
            duration: d?,
            u,
            v,
        })
    }

    /// `lissajous ... amplitude [A, B] at [F1, F2] in plane P`.
    fn lissajous(
        &mut self,
        amplitude: &Spanned<Expr>,
        frequency: &Spanned<Expr>,
        plane: &ast::Name,
    ) -> Option<Pattern> {
        let a = self.pair(amplitude, Dim::LENGTH, "Lissajous amplitude");
        let f = self.pair(frequency, Dim::FREQUENCY, "Lissajous frequency");
        let (u, v) = self.plane(plane)?;
        Some(Pattern::Lissajous {
            amplitude: a?,
            frequency: f?,
            u,
            v,
        })
    }

    /// A scalar in `dim` greater than zero.
    fn positive(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<f64> {
        let x = self.scalar(e, dim, what)?;
        if x > 0.0 && x.is_finite() {
            Some(x)
        } else {
            let d = InvalidValue::PatternSize { what }.diag(e.span);
            self.push(d);
            None
        }
    }

    /// `[a, b]` in `dim`, both greater than zero.
    fn pair(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<[f64; 2]> {
        let v = self.dvec(e, dim, what)?;
        if v.len() != 2 {
            let d = WrongLength::Axes {
                what,
                n: 2,
                found: v.len(),
            }
            .diag(e.span);
            self.push(d);
            return None;
        }
        if !(v[0] > 0.0 && v[1] > 0.0 && v[0].is_finite() && v[1].is_finite()) {
            let d = InvalidValue::PatternSize { what }.diag(e.span);
            self.push(d);
            return None;
        }
        Some([v[0], v[1]])
    }

    /// The base-frame axes of `in plane P` (`xy`: x then y).
    fn plane(&mut self, plane: &ast::Name) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let axis = |c: char| match c {
            'x' => Some(Vector3::x()),
            'y' => Some(Vector3::y()),
            'z' => Some(Vector3::z()),
            _ => None,
        };
        let cs: Vec<char> = plane.node.chars().collect();
        match cs.as_slice() {
            [a, b] if a != b => {
                if let (Some(u), Some(v)) = (axis(*a), axis(*b)) {
                    return Some((u, v));
                }
            }
            _ => {}
        }
        let d = InvalidValue::Plane { plane: &plane.node }.diag(plane.span);
        self.push(d);
        None
    }

    /// One `Pattern` action per Cartesian target; other targets are reported.
    fn pattern_targets(
        &mut self,
        targets: &[Spanned<Expr>],
        pattern: Option<Pattern>,
        elements: &[Element],
    ) -> Vec<Action> {
        let els = self.cartesian_targets(targets, elements);
        let Some(pattern) = pattern else {
            return Vec::new();
        };
        els.into_iter()
            .map(|element| Action::Pattern {
                element,
                pattern: pattern.clone(),
            })
            .collect()
    }
}
