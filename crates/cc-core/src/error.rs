//! Error types. Each names the thing that is wrong and why; none is ever a panic.

use thiserror::Error;

/// A bad argument to an algorithm: wrong length or a non-finite entry.
///
/// Small and `Copy`, so checking inputs on the hot path costs nothing to report.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum InputError {
    /// The slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Length {
        /// Which argument (e.g. `"q"`).
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length that was passed.
        got: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{what}[{index}] is {value}; every entry must be finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A result came out NaN or infinite although every input was finite: an input (e.g. a
    /// velocity of 1e200) is too large for the arithmetic.
    #[error("{what} is not finite although every input was: an input is too large for this model")]
    NonFiniteResult {
        /// Which result (e.g. `"rnea: tau"`).
        what: &'static str,
    },
    /// A call that continues from an earlier one found the workspace holding no current result
    /// of it (e.g. [`crate::chain::solve_after_model`] without a preceding
    /// [`crate::chain::joint_space_model`]).
    #[error("{what} is not current in the workspace: call {call} first")]
    NotCurrent {
        /// What is missing (e.g. `"the joint-space model"`).
        what: &'static str,
        /// The call that computes it.
        call: &'static str,
    },
}

/// Why a body's mass or rotational inertia about its CoM is not that of a real body
/// ([`crate::arm::model::validate_inertia`]). Principal moments ascending, kg·m².
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum InertiaError {
    /// The mass is negative or not finite.
    #[error("mass {mass} must be finite and ≥ 0")]
    Mass {
        /// The mass, kg.
        mass: f64,
    },
    /// An entry of the inertia is NaN or infinite.
    #[error("inertia has a non-finite entry")]
    NonFinite,
    /// The inertia matrix is not symmetric.
    #[error("inertia is not symmetric")]
    NotSymmetric,
    /// A principal moment is negative.
    #[error(
        "inertia is not positive semi-definite (principal moments {:.6e}, {:.6e}, {:.6e})",
        .moments[0], .moments[1], .moments[2]
    )]
    NotPositive {
        /// The principal moments.
        moments: [f64; 3],
    },
    /// The principal moments violate `I₁ + I₂ ≥ I₃`: no mass distribution has them.
    #[error(
        "inertia violates the triangle inequality (principal moments {:.6e}, {:.6e}, {:.6e}): no real body has it",
        .moments[0], .moments[1], .moments[2]
    )]
    Triangle {
        /// The principal moments.
        moments: [f64; 3],
    },
}

impl InertiaError {
    /// Whether an inertia policy (warn, fix: [`crate::arm::InertiaPolicy`]) may accept or
    /// repair it: an unphysical but finite inertia may be; a bad mass or a non-finite entry
    /// never is.
    pub fn policy_applies(&self) -> bool {
        matches!(self, Self::NotSymmetric | Self::NotPositive { .. } | Self::Triangle { .. })
    }
}

/// A model that cannot be built: a malformed or unsupported URDF, or inconsistent parts.
///
/// The message names the file (when there is one), the line (when the element has one), the
/// element and the reason, e.g.
/// `panda.urdf:123: joint 'panda_joint4' <limit>: attribute 'velocity' is missing`.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{}{element}: {reason}", source_prefix(.source_name, .line))]
pub struct ModelError {
    /// File path or a label such as `<string>`; `None` when built from parts.
    pub source_name: Option<String>,
    /// 1-based line of the element in its file, when it comes from one.
    pub line: Option<usize>,
    /// The element at fault, e.g. `joint 'elbow'` or `link 'tool'`.
    pub element: String,
    /// Why it is rejected.
    pub reason: String,
}

fn source_prefix(s: &Option<String>, line: &Option<usize>) -> String {
    match (s, line) {
        (Some(s), Some(l)) => format!("{s}:{l}: "),
        (Some(s), None) => format!("{s}: "),
        (None, Some(l)) => format!("line {l}: "),
        (None, None) => String::new(),
    }
}

impl ModelError {
    /// A model error about `element` for `reason`, without a file.
    pub fn new(element: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { source_name: None, line: None, element: element.into(), reason: reason.into() }
    }

    /// The same error, at 1-based `line` of its source.
    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    /// Where it is: `file:line`, `file`, or `line N` (empty when nothing is known).
    pub fn place(&self) -> String {
        source_prefix(&self.source_name, &self.line).trim_end_matches(": ").to_string()
    }

    /// The same error, attributed to `source` (a path or label).
    pub fn in_source(mut self, source: impl Into<String>) -> Self {
        self.source_name = Some(source.into());
        self
    }
}

/// Checks that `x` has length `expected` and finite entries.
#[inline]
pub fn check_vector(what: &'static str, x: &[f64], expected: usize) -> Result<(), InputError> {
    if x.len() != expected {
        return Err(InputError::Length { what, expected, got: x.len() });
    }
    check_finite(what, x)
}

/// Checks that a result is finite (one pass over it): `Err(NonFiniteResult)` naming `what`
/// when an input too large for the arithmetic made it overflow.
#[inline]
pub fn check_result(what: &'static str, x: &[f64]) -> Result<(), InputError> {
    // On the exponent bits (all ones: inf or NaN), without early exit, so the loop vectorises.
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let mut non_finite = 0u64;
    for v in x {
        non_finite |= u64::from(v.to_bits() & EXPONENT == EXPONENT);
    }
    if non_finite == 0 { Ok(()) } else { Err(InputError::NonFiniteResult { what }) }
}

/// Checks that every entry of `x` is finite.
#[inline]
pub fn check_finite(what: &'static str, x: &[f64]) -> Result<(), InputError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NonFinite { what, index, value: x[index] }),
        None => Ok(()),
    }
}

/// A closed-chain dynamics call that cannot produce a physical answer.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum DynamicsError {
    /// A bad argument.
    #[error(transparent)]
    Input(#[from] InputError),
    /// `D(q)` (eq. 43) is not positive definite at this state.
    #[error("the closed-chain inertia matrix D (eq. 43) is not positive definite (pivot {pivot})")]
    SingularInertia {
        /// First failing pivot.
        pivot: usize,
    },
    /// `J_iw J_iwᵀ` is singular: arm `arm` is at a kinematic singularity, so `J⁺` (and the
    /// built-in pseudovelocities, eq. 52) is undefined.
    #[error("arm {arm}'s Jacobian J_iw has lost rank (J·Jᵀ is singular): the arm is at a kinematic singularity")]
    SingularJacobian {
        /// Index of the arm.
        arm: usize,
    },
    /// `U = [A; B]` (eq. 53) is singular: the pseudovelocities do not complement the constraints.
    #[error("U = [A; B] (eq. 53) is singular (column {column}): the pseudovelocity matrix B does not complement A")]
    SingularU {
        /// First failing column.
        column: usize,
    },
    /// A result came out NaN or infinite although every input was finite.
    #[error("{what} is not finite (the state is numerically degenerate)")]
    NonFiniteResult {
        /// Which result.
        what: &'static str,
    },
    /// The model does not support what was asked.
    #[error("{what} is not available for this model: {reason}")]
    Unsupported {
        /// What was asked.
        what: &'static str,
        /// Why not.
        reason: &'static str,
    },
    /// `A D⁻¹ Aᵀ` (eq. 50) is singular: the constraint Jacobian A = ΨᵀJ has lost rank, e.g. an
    /// arm is at a kinematic singularity.
    #[error(
        "A·D⁻¹·Aᵀ (eq. 50) is singular (pivot {pivot}): the constraint Jacobian A = ΨᵀJ lost rank — is an arm at a kinematic singularity?"
    )]
    SingularConstraint {
        /// First failing pivot.
        pivot: usize,
    },
    /// A control step asked for the optimal internal-force reference of a controller that has
    /// no optimal problem (`Controller::set_optimal`).
    #[error("the optimal internal-force reference needs an optimal problem: call Controller::set_optimal first")]
    NoOptimalProblem,
}

/// `text` safe to print on a terminal: every control character but newline and tab is escaped
/// (`\u{1b}` for ESC), so a name from a file (an ANSI escape in a scenario name, a carriage
/// return in a link name) cannot move the cursor, recolour or clear the user's terminal.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let unsafe_char = |c: char| c.is_control() && c != '\n' && c != '\t';
    if !text.chars().any(unsafe_char) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if unsafe_char(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}
