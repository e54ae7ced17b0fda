//! The thesis's hardware results (Tables 4.3–4.5) and controller settings (Eqns 4.6, 4.11–4.16,
//! Tables 4.1–4.2), as numbers for the simulated experiments and the report.

/// Nominal Cartesian stiffness settings, N/m (Eqns 4.11–4.13).
pub const STIFFNESS_SETTINGS: [f64; 3] = [500.0, 400.0, 300.0];
/// Rotational endpoint stiffness, N·m/rad.
pub const ROT_STIFFNESS: f64 = 5.0;
/// Joint stiffness (Eqn 4.14), N·m/rad, S0..W2.
pub const KQ: [f64; 7] = [0.005, 12.0, 5.0, 0.005, 0.005, 0.005, 0.005];
/// Endpoint damping (Eqn 4.15), N·s/m and N·m·s/rad.
pub const BX: [f64; 6] = [20.0, 30.0, 20.0, 0.3, 0.5, 0.8];
/// Joint damping (Eqn 4.16), N·m·s/rad.
pub const BQ: [f64; 7] = [0.01; 7];
/// Reflected motor inertias (Eqn 4.6), kg·m².
pub const REFLECTED_INERTIA: [f64; 7] = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044];
/// Table 4.2 nominal angles, left and right arm, rad.
pub const Q0_LEFT: [f64; 7] = [-0.0820, 0.2963, -1.3254, 1.7641, 0.4177, -1.1360, -1.7603];
pub const Q0_RIGHT: [f64; 7] = [0.0820, 0.2963, 1.3254, 1.7641, -0.4177, -1.1360, 1.7603];
/// Table 4.1 start positions of the left and right hand, m (hand pointing down).
pub const X0_LEFT: [f64; 3] = [0.80, 0.135, 0.211];
pub const X0_RIGHT: [f64; 3] = [0.80, -0.135, 0.211];
/// Mass of the linkage bolted between the hands, kg.
pub const LINKAGE_MASS: f64 = 0.265;

/// One row of a hardware table: nominal stiffness, left, right, linkage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HardwareRow {
    pub nominal: f64,
    pub left: f64,
    pub right: f64,
    pub linkage: f64,
    /// The errors the thesis prints, percent: left, right, linkage against the expected value,
    /// linkage against the measured sum (absent in Table 4.3).
    pub errors: [Option<f64>; 4],
}

/// Table 4.3 (expected k_x 504.0 / 404.0 / 304.0 N/m): fitted static stiffness, N/m.
pub const TABLE_4_3: [HardwareRow; 3] = [
    HardwareRow {
        nominal: 500.0,
        left: 509.4,
        right: 509.0,
        linkage: 996.6,
        errors: [Some(1.1), Some(0.9), Some(1.1), None],
    },
    HardwareRow {
        nominal: 400.0,
        left: 404.6,
        right: 405.1,
        linkage: 801.1,
        errors: [Some(0.2), Some(0.3), Some(0.9), None],
    },
    HardwareRow {
        nominal: 300.0,
        left: 303.4,
        right: 308.1,
        linkage: 594.2,
        errors: [Some(0.2), Some(1.4), Some(2.3), None],
    },
];
/// Table 4.3 expected single-arm stiffness, N/m.
pub const TABLE_4_3_EXPECTED: [f64; 3] = [504.0, 404.0, 304.0];
/// Table 4.4 (expected b_x 31.4 N·s/m): fitted damping, N·s/m.
pub const TABLE_4_4: [HardwareRow; 3] = [
    HardwareRow {
        nominal: 500.0,
        left: 36.2,
        right: 44.3,
        linkage: 85.6,
        errors: [Some(15.4), Some(41.1), Some(36.3), Some(6.3)],
    },
    HardwareRow {
        nominal: 400.0,
        left: 36.7,
        right: 49.2,
        linkage: 82.9,
        errors: [Some(16.9), Some(56.8), Some(32.1), Some(3.6)],
    },
    HardwareRow {
        nominal: 300.0,
        left: 46.1,
        right: 80.4,
        linkage: 96.8,
        errors: [Some(47.0), Some(156.0), Some(54.1), Some(23.5)],
    },
];
pub const TABLE_4_4_EXPECTED: f64 = 31.4;
/// Table 4.5 (expected m_x,URDF 4.40 kg, m_x 11.53 kg): fitted inertia, kg.
pub const TABLE_4_5: [HardwareRow; 3] = [
    HardwareRow {
        nominal: 500.0,
        left: 6.89,
        right: 6.40,
        linkage: 18.7,
        errors: [Some(40.1), Some(44.3), Some(17.6), Some(41.5)],
    },
    HardwareRow {
        nominal: 400.0,
        left: 6.81,
        right: 6.31,
        linkage: 17.9,
        errors: [Some(40.8), Some(45.1), Some(20.6), Some(38.0)],
    },
    HardwareRow {
        nominal: 300.0,
        left: 6.43,
        right: 4.40,
        linkage: 16.9,
        errors: [Some(44.1), Some(61.8), Some(25.1), Some(57.1)],
    },
];
pub const TABLE_4_5_EXPECTED_URDF: f64 = 4.40;
pub const TABLE_4_5_EXPECTED: f64 = 11.53;
