//! Errors of the kernel's checked entry points and of runs that blow up.

/// Why the kernel refused a request or stopped a run.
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
}
