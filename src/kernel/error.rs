//! Errors of the kernel's checked entry points and of runs that blow up.

use super::body::BodyError;
use super::params::{CoeffError, HistoryError, ParamError};

/// Why the kernel refused a request or stopped a run: what is wrong and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KernelError {
    /// A body's state became (or was given) non-finite: the run blew up.
    #[error("body {index} has a non-finite {what} at step {step} (the state blew up: reduce dt?)")]
    NonFinite {
        /// Body index (input order).
        index: usize,
        /// What is not finite: `position`, `angle`, `velocity`, `angular velocity`, `force`
        /// or `torque`.
        what: &'static str,
        /// The step at which it was found.
        step: u64,
    },
    /// The pair energy or a work tally is not finite although every state is (the
    /// coefficients or the state overflow them).
    #[error("the {what} is not finite at step {step} (the coefficients or the state overflow)")]
    NonFiniteEnergy {
        /// `pair energy`, `work of the j_a excess`, `work of damping and friction` or `contact
        /// force` (a recorded contact with a non-finite number).
        what: &'static str,
        /// The step at which it was found.
        step: u64,
    },
    /// A per-body list of the wrong length.
    #[error("{what}: {got} given for {expected} bodies (one per body)")]
    Length {
        /// Which list (`states`, `force field bodies`, `reference angles`, `poses`,
        /// `twists`).
        what: &'static str,
        /// The number of bodies.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A time step that is not finite and > 0.
    #[error("time step must be finite and > 0, got {0}")]
    TimeStep(f64),
    /// A Verlet skin that is not finite and >= 0.
    #[error("Verlet skin must be finite and >= 0, got {0}")]
    Skin(f64),
    /// A pair-style parameter (or gravity) out of its range.
    #[error("bad parameter: {0}")]
    Param(#[from] ParamError),
    /// A pair coefficient out of its range, or a bad type.
    #[error(transparent)]
    Coeff(#[from] CoeffError),
    /// Friction-history parameters out of their range.
    #[error(transparent)]
    History(#[from] HistoryError),
    /// A body's static data (shape, mass, inertia, type) is invalid.
    #[error("body {index}: {source}")]
    Body {
        /// Body index.
        index: usize,
        /// What is wrong.
        source: BodyError,
    },
    /// A body's initial state is invalid (not finite).
    #[error("body {index}: initial state: {source}")]
    State {
        /// Body index.
        index: usize,
        /// What is wrong.
        source: BodyError,
    },
    /// A per-body number that must be finite is not.
    #[error("{what} {index} is not finite")]
    NotFinite {
        /// What (`reference angle`).
        what: &'static str,
        /// Body index.
        index: usize,
    },
    /// A checkpoint that does not fit this run (other bodies, a torn or edited file).
    #[error("checkpoint does not fit this run: {0}")]
    Checkpoint(String),
    /// A body index out of range.
    #[error("no body {index}: there are {len}")]
    Index {
        /// The index given.
        index: usize,
        /// The number of bodies.
        len: usize,
    },
}
