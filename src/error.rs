//! The one error type of the command line: every failure names its input and what is wrong.

use std::fmt;

/// A failure that the user can act on. The CLI prints it on one line and exits with code 2.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// What the failure is about: a file path, a surface spec, an option.
    pub input: String,
    /// What is wrong with it.
    pub problem: String,
}

impl Error {
    pub fn new(input: impl Into<String>, problem: impl Into<String>) -> Error {
        Error {
            input: input.into(),
            problem: problem.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line, whatever the underlying messages contain.
        let problem = self.problem.replace(['\n', '\r'], " ");
        write!(f, "{}: {}", self.input, problem)
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
