//! Errors raised when a controller or an element is configured with bad values (wrong sizes, negative limits, unknown indices).

use crate::diagnostics::Diagnostic;

/// Why a controller configuration or a per-tick parameter set was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A vector or matrix has the wrong size for the chain it acts on.
    #[error("{what} has size {got}, expected {expected}")]
    SizeMismatch {
        what: String,
        expected: usize,
        got: usize,
    },
    /// A limit, gain or threshold is negative, NaN or infinite where that makes no sense.
    #[error("{what} must be finite and non-negative, got {value}")]
    BadValue { what: String, value: f64 },
    /// An element refers to a chain or frame slot that the controller does not have.
    #[error("{what} index {index} is out of range (the controller has {count})")]
    BadIndex {
        what: String,
        index: usize,
        count: usize,
    },
    /// A chain's degree-of-freedom index is outside the robot's torque vector, or appears twice.
    #[error(
        "chain {chain}: degree of freedom {dof} is invalid for a robot with {num_dof} degrees of freedom"
    )]
    BadDof {
        chain: usize,
        dof: usize,
        num_dof: usize,
    },
    /// The nullspace and inertia-shaping elements use fixed-size decompositions up to [`crate::control::MAX_FIXED_DOF`] joints.
    #[error("{what} supports chains of at most {max} joints, this chain has {got}")]
    TooManyDofs {
        what: String,
        max: usize,
        got: usize,
    },
    /// Per-tick parameters of the wrong kind were given to an element.
    #[error("element {index} is a {expected} element but got {got} parameters")]
    WrongParams {
        index: usize,
        expected: &'static str,
        got: &'static str,
    },
    /// A task-axis list could not be read.
    #[error("unknown task axis `{0}`; expected a subset of x,y,z,rx,ry,rz")]
    BadAxis(String),
}

impl ControlError {
    /// A stable diagnostic code.
    pub fn code(&self) -> &'static str {
        match self {
            ControlError::SizeMismatch { .. } => "imp::control::size-mismatch",
            ControlError::BadValue { .. } => "imp::control::bad-value",
            ControlError::BadIndex { .. } => "imp::control::bad-index",
            ControlError::BadDof { .. } => "imp::control::bad-dof",
            ControlError::TooManyDofs { .. } => "imp::control::too-many-dofs",
            ControlError::WrongParams { .. } => "imp::control::wrong-params",
            ControlError::BadAxis(_) => "imp::control::bad-axis",
        }
    }

    /// A help line saying how to fix the configuration.
    pub fn help(&self) -> String {
        match self {
            ControlError::SizeMismatch { expected, .. } => {
                format!(
                    "give exactly {expected} values, one per joint of the chain (or per task axis)"
                )
            }
            ControlError::BadValue { .. } => "use a finite value that is zero or larger".into(),
            ControlError::BadIndex { count, .. } => {
                format!("use an index below {count}")
            }
            ControlError::BadDof { num_dof, .. } => {
                format!("each chain lists distinct joint indices below {num_dof}")
            }
            ControlError::TooManyDofs { max, .. } => format!(
                "split the chain, or use joint/Cartesian elements, which have no size limit (max {max})"
            ),
            ControlError::WrongParams { expected, .. } => {
                format!("pass {expected} parameters to this element")
            }
            ControlError::BadAxis(_) => "write axes like `x,y,rz`".into(),
        }
    }

    /// The error as a shared diagnostic (no source span: controllers are built from checked schedules).
    pub fn to_diagnostic(&self) -> Diagnostic {
        Diagnostic::error(self.code(), self.to_string()).with_help(self.help())
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn check_nonneg(what: &str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::BadValue {
            what: what.to_string(),
            value,
        })
    }
}

/// Checks that a slice or vector has the expected length.
pub(crate) fn check_len(what: &str, expected: usize, got: usize) -> Result<(), ControlError> {
    if expected == got {
        Ok(())
    } else {
        Err(ControlError::SizeMismatch {
            what: what.to_string(),
            expected,
            got,
        })
    }
}
