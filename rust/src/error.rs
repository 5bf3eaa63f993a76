//! One error type for the whole core. The Python bindings map [`Error::Input`] to
//! `SketchError` (a `ValueError`) and everything else to `AlphaContoursError`.

use thiserror::Error;

/// Every fallible operation of the core returns this error.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// The input is unusable: unreadable file, bad syntax, NaN coordinates, no strokes...
    /// `context` names the file and/or stroke when known.
    #[error("{context}{message}")]
    Input { context: String, message: String },
    /// A stage of the algorithm failed on valid input (a bug or an unhandled degeneracy).
    #[error("stage '{stage}' failed: {message}")]
    Stage {
        stage: &'static str,
        message: String,
    },
}

impl Error {
    /// Bad input, no file context.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input {
            context: String::new(),
            message: message.into(),
        }
    }

    /// Bad input in a named file (`"path: "` is prefixed to the message).
    pub fn input_in(file: &str, message: impl Into<String>) -> Self {
        Error::Input {
            context: if file.is_empty() {
                String::new()
            } else {
                format!("{file}: ")
            },
            message: message.into(),
        }
    }

    /// A failure inside a named pipeline stage.
    pub fn stage(stage: &'static str, message: impl Into<String>) -> Self {
        Error::Stage {
            stage,
            message: message.into(),
        }
    }

    /// Prefix the context (e.g. the file name) of an input error.
    pub fn with_file(self, file: &str) -> Self {
        match self {
            Error::Input { context, message } if !file.is_empty() => Error::Input {
                context: format!("{file}: {context}"),
                message,
            },
            other => other,
        }
    }

    /// True for bad-input errors.
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. })
    }
}

pub type Result<T> = std::result::Result<T, Error>;
