//! Minimal spatial algebra for the tree algorithms: rigid-body inertias and 6-D motion and force
//! vectors stored as `[linear; angular]` pairs of 3-vectors, all expressed at the world origin.

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

/// A rigid body's inertia in some frame: mass, centre of mass and rotational inertia about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the frame's axes.
    pub inertia_com: Matrix3<f64>,
}

impl Inertia {
    pub fn zero() -> Self {
        Inertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// This inertia seen from a frame in which the current frame sits at `pose`.
    pub fn transformed(&self, pose: &IsometryMatrix3<f64>) -> Inertia {
        let r = pose.rotation.matrix();
        Inertia {
            mass: self.mass,
            com: r * self.com + pose.translation.vector,
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// The sum of two inertias given in the same frame.
    pub fn add(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: self.inertia_com + other.inertia_com,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |i: &Inertia| {
            let d = i.com - com;
            i.inertia_com + i.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        Inertia {
            mass: m,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// An inertia expressed about the world origin: mass, first moment `h = m c` and rotational
/// inertia about the origin. Adding two is plain addition, which makes composite inertias cheap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WorldInertia {
    pub mass: f64,
    pub h: Vector3<f64>,
    pub i_o: Matrix3<f64>,
}

impl WorldInertia {
    pub fn zero() -> Self {
        WorldInertia {
            mass: 0.0,
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }

    /// `local` (in body axes) for a body whose frame is at `pose` in the world.
    pub fn from_local(local: &Inertia, pose: &IsometryMatrix3<f64>) -> Self {
        let r = pose.rotation.matrix();
        let c = r * local.com + pose.translation.vector;
        let ic = r * local.inertia_com * r.transpose();
        let m = local.mass;
        WorldInertia {
            mass: m,
            h: c * m,
            i_o: ic + m * (Matrix3::identity() * c.norm_squared() - c * c.transpose()),
        }
    }

    pub fn add_assign(&mut self, o: &WorldInertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.i_o += o.i_o;
    }

    /// The momentum (force) `Y * m` of a spatial motion `m` at the origin.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            lin: m.lin * self.mass - self.h.cross(&m.ang),
            ang: self.h.cross(&m.lin) + self.i_o * m.ang,
        }
    }
}

/// A spatial motion (twist or acceleration) at the world origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Motion {
    pub lin: Vector3<f64>,
    pub ang: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Motion {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    #[inline]
    pub fn scaled(&self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }

    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }

    /// The motion cross product `self ×ₘ m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// The force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// The power pairing `self · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
}

/// A spatial force (wrench) at the world origin: force and moment about the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Force {
    pub lin: Vector3<f64>,
    pub ang: Vector3<f64>,
}

impl Force {
    pub fn zero() -> Self {
        Force {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    #[inline]
    pub fn add_assign(&mut self, o: &Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}
