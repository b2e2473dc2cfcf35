//! The walking layer's errors, by kind, each with its message: callers match on the kind (the
//! CLI picks its exit code from it) and print the message, which names what is wrong.

/// What went wrong in the walking layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The options are out of range or inconsistent (`options::validate`).
    #[error("{0}")]
    Options(String),
    /// The robot does not fit the walking model, or a naive pose cannot be reached.
    #[error("{0}")]
    Robot(String),
    /// A dynamics evaluation failed (a degenerate contact, a value that is not finite).
    #[error("{0}")]
    Evaluation(String),
    /// The problem could not be assembled or solved (no start converged, a stage failed).
    #[error("{0}")]
    Solve(String),
    /// The feedback layer: a table, a grid, a law or a simulation that cannot be built.
    #[error("{0}")]
    Feedback(String),
}

impl From<optimizer::EvalError> for Error {
    fn from(e: optimizer::EvalError) -> Self {
        Error::Evaluation(e.to_string())
    }
}

/// For callers that report errors as text (the CLI's `Result<_, String>`).
impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}
