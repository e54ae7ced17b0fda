//! Physical dimensions as exponents of metre, kilogram, second and radian; unit parsing to SI.

use std::fmt;

/// Exponents of m, kg, s and rad. Radians are tracked so that `N/m` and `Nm/rad` differ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    pub m: i8,
    pub kg: i8,
    pub s: i8,
    pub rad: i8,
}

impl Dim {
    pub const NONE: Dim = Dim::new(0, 0, 0, 0);
    pub const LENGTH: Dim = Dim::new(1, 0, 0, 0);
    pub const MASS: Dim = Dim::new(0, 1, 0, 0);
    pub const TIME: Dim = Dim::new(0, 0, 1, 0);
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 1);
    pub const FREQUENCY: Dim = Dim::new(0, 0, -1, 0);
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0);
    pub const TORQUE: Dim = Dim::new(2, 1, -2, 0);
    pub const SPEED: Dim = Dim::new(1, 0, -1, 0);
    pub const ANGULAR_SPEED: Dim = Dim::new(0, 0, -1, 1);
    pub const LIN_STIFFNESS: Dim = Dim::new(0, 1, -2, 0);
    pub const ROT_STIFFNESS: Dim = Dim::new(2, 1, -2, -1);
    pub const LIN_DAMPING: Dim = Dim::new(0, 1, -1, 0);
    pub const ROT_DAMPING: Dim = Dim::new(2, 1, -1, -1);
    pub const INERTIA: Dim = Dim::new(2, 1, 0, 0);
    pub const FORCE_RATE: Dim = Dim::new(1, 1, -3, 0);
    pub const TORQUE_RATE: Dim = Dim::new(2, 1, -3, 0);
    /// Reference speed per newton of force error (a force element's admittance), m/(s·N).
    pub const ADMITTANCE: Dim = Dim::new(0, -1, 1, 0);

    pub const fn new(m: i8, kg: i8, s: i8, rad: i8) -> Dim {
        Dim { m, kg, s, rad }
    }

    pub fn times(self, o: Dim) -> Dim {
        Dim::new(
            self.m.saturating_add(o.m),
            self.kg.saturating_add(o.kg),
            self.s.saturating_add(o.s),
            self.rad.saturating_add(o.rad),
        )
    }

    pub fn inv(self) -> Dim {
        Dim::new(
            self.m.saturating_neg(),
            self.kg.saturating_neg(),
            self.s.saturating_neg(),
            self.rad.saturating_neg(),
        )
    }

    pub fn pow(self, p: i8) -> Dim {
        Dim::new(
            self.m.saturating_mul(p),
            self.kg.saturating_mul(p),
            self.s.saturating_mul(p),
            self.rad.saturating_mul(p),
        )
    }

    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const NAMED: &[(Dim, &str)] = &[
            (Dim::NONE, "no unit"),
            (Dim::LENGTH, "m"),
            (Dim::MASS, "kg"),
            (Dim::TIME, "s"),
            (Dim::ANGLE, "rad"),
            (Dim::FREQUENCY, "Hz"),
            (Dim::FORCE, "N"),
            (Dim::TORQUE, "Nm"),
            (Dim::SPEED, "m/s"),
            (Dim::ANGULAR_SPEED, "rad/s"),
            (Dim::LIN_STIFFNESS, "N/m"),
            (Dim::ROT_STIFFNESS, "Nm/rad"),
            (Dim::LIN_DAMPING, "Ns/m"),
            (Dim::ROT_DAMPING, "Nms/rad"),
            (Dim::INERTIA, "kg*m^2"),
            (Dim::FORCE_RATE, "N/s"),
            (Dim::TORQUE_RATE, "Nm/s"),
            (Dim::ADMITTANCE, "m/s/N"),
        ];
        if let Some((_, n)) = NAMED.iter().find(|(d, _)| d == self) {
            return f.write_str(n);
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (e, sym) in [
            (self.kg, "kg"),
            (self.m, "m"),
            (self.s, "s"),
            (self.rad, "rad"),
        ] {
            let part = |e: i8| {
                if e == 1 {
                    sym.to_string()
                } else {
                    format!("{sym}^{e}")
                }
            };
            if e > 0 {
                num.push(part(e));
            } else if e < 0 {
                den.push(part(-e));
            }
        }
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        if den.is_empty() {
            f.write_str(&n)
        } else {
            write!(f, "{n}/{}", den.join("*"))
        }
    }
}

/// The SI scale and dimension of one unit symbol.
fn symbol(s: &str) -> Option<(f64, Dim)> {
    Some(match s {
        "N" => (1.0, Dim::FORCE),
        "Nm" => (1.0, Dim::TORQUE),
        "Ns" => (1.0, Dim::FORCE.times(Dim::TIME)),
        "Nms" => (1.0, Dim::TORQUE.times(Dim::TIME)),
        "kHz" => (1000.0, Dim::FREQUENCY),
        "Hz" => (1.0, Dim::FREQUENCY),
        "kg" => (1.0, Dim::MASS),
        "g" => (1e-3, Dim::MASS),
        "km" => (1000.0, Dim::LENGTH),
        "m" => (1.0, Dim::LENGTH),
        "cm" => (1e-2, Dim::LENGTH),
        "mm" => (1e-3, Dim::LENGTH),
        "s" => (1.0, Dim::TIME),
        "ms" => (1e-3, Dim::TIME),
        "min" => (60.0, Dim::TIME),
        "rad" => (1.0, Dim::ANGLE),
        "deg" => (std::f64::consts::PI / 180.0, Dim::ANGLE),
        _ => return None,
    })
}

/// Parses a unit such as `Nms/rad`, `kg*m^2` or `m/s^2` into (SI scale, dimension).
/// Everything after the first `/` is in the denominator, as in `N/m/s`.
pub fn parse_unit(text: &str) -> Result<(f64, Dim), String> {
    let mut scale = 1.0;
    let mut dim = Dim::NONE;
    let mut denominator = false;
    let mut rest = text;
    loop {
        let end = rest.find(['*', '/', '·']).unwrap_or(rest.len());
        let factor = &rest[..end];
        let (sym, power) = match factor.split_once('^') {
            Some((s, p)) => (
                s,
                p.parse::<i8>()
                    .map_err(|_| format!("bad power `{p}` in unit `{text}`"))?,
            ),
            None => (factor, 1),
        };
        let (sc, d) = symbol(sym).ok_or_else(|| format!("unknown unit `{sym}`"))?;
        let power = if denominator { -power } else { power };
        scale *= sc.powi(power as i32);
        dim = dim.times(d.pow(power));
        if end == rest.len() {
            break;
        }
        let op = rest[end..].chars().next().unwrap_or('*');
        if op == '/' {
            denominator = true;
        }
        rest = &rest[end + op.len_utf8()..];
    }
    Ok((scale, dim))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_units_convert_to_si() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let (s, d) = parse_unit("N/m").unwrap();
        assert!(close(s, 1.0) && d == Dim::LIN_STIFFNESS);
        let (_, d) = parse_unit("Nm/rad").unwrap();
        assert_eq!(d, Dim::ROT_STIFFNESS);
        let (_, d) = parse_unit("Nms/rad").unwrap();
        assert_eq!(d, Dim::ROT_DAMPING);
        let (_, d) = parse_unit("Ns/m").unwrap();
        assert_eq!(d, Dim::LIN_DAMPING);
        let (s, d) = parse_unit("cm").unwrap();
        assert!(close(s, 0.01) && d == Dim::LENGTH);
        let (s, d) = parse_unit("deg").unwrap();
        assert!(close(s, std::f64::consts::PI / 180.0) && d == Dim::ANGLE);
        let (s, d) = parse_unit("kHz").unwrap();
        assert!(close(s, 1000.0) && d == Dim::FREQUENCY);
        let (s, d) = parse_unit("cm/s").unwrap();
        assert!(close(s, 0.01) && d == Dim::SPEED);
        let (_, d) = parse_unit("kg*m^2").unwrap();
        assert_eq!(d, Dim::INERTIA);
        assert_eq!(Dim::LIN_STIFFNESS.to_string(), "N/m");
        assert_eq!(Dim::new(1, 0, -2, 0).to_string(), "m/s^2");
        assert!(parse_unit("furlong").is_err());
    }
}
