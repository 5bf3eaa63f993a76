//! One error type for the whole core, with a typed [`ErrorKind`] and the failing
//! [`Stage`]. The Python bindings map [`ErrorKind::Input`] to `SketchError` (a
//! `ValueError`) and the other kinds to `AlphaContoursError`, with `.stage` and `.kind`.

use thiserror::Error;

use crate::stage::Stage;

/// What kind of failure an [`Error`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The input is unusable: unreadable file, bad syntax, NaN coordinates, no strokes, an
    /// option out of range.
    Input,
    /// Valid input whose geometry the floating-point resolution of its coordinates cannot
    /// resolve (features below 1e-16 of the coordinates, a sketch tiny for its distance
    /// from the origin). The pipeline retries such a failure in the input's own frame.
    Precision,
    /// A broken invariant of the core (a bug, or an unhandled degeneracy): never retried,
    /// worth reporting.
    Internal,
}

impl ErrorKind {
    /// `"input"`, `"precision"` or `"internal"` (the Python exceptions' `.kind`).
    pub const fn as_str(self) -> &'static str {
        match self {
            ErrorKind::Input => "input",
            ErrorKind::Precision => "precision",
            ErrorKind::Internal => "internal",
        }
    }
}

/// Every fallible operation of the core returns this error.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// The input is unusable ([`ErrorKind::Input`]). `context` names the file and/or
    /// stroke when known.
    #[error("{context}{message}")]
    Input { context: String, message: String },
    /// A stage of the algorithm failed on valid input: `kind` is
    /// [`ErrorKind::Precision`] or [`ErrorKind::Internal`].
    #[error("stage '{stage}' failed: {}{message}", if *kind == ErrorKind::Internal { "internal error: " } else { "" })]
    Stage {
        stage: Stage,
        kind: ErrorKind,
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

    /// Stage `stage` failed for lack of floating-point resolution ([`ErrorKind::Precision`]).
    pub fn precision(stage: Stage, message: impl Into<String>) -> Self {
        Error::Stage {
            stage,
            kind: ErrorKind::Precision,
            message: message.into(),
        }
    }

    /// An invariant of stage `stage` is broken ([`ErrorKind::Internal`]: a bug).
    pub fn internal(stage: Stage, message: impl Into<String>) -> Self {
        Error::Stage {
            stage,
            kind: ErrorKind::Internal,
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

    /// The kind of failure.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Input { .. } => ErrorKind::Input,
            Error::Stage { kind, .. } => *kind,
        }
    }

    /// The stage that failed (`None` for input errors).
    pub fn stage(&self) -> Option<Stage> {
        match self {
            Error::Input { .. } => None,
            Error::Stage { stage, .. } => Some(*stage),
        }
    }

    /// True for bad-input errors.
    pub fn is_input(&self) -> bool {
        self.kind() == ErrorKind::Input
    }
}

pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_and_messages() {
        let e = Error::input_in("a.svg", "no strokes");
        assert_eq!((e.kind(), e.stage()), (ErrorKind::Input, None));
        assert_eq!(e.to_string(), "a.svg: no strokes");
        let e = Error::precision(Stage::Manifold, "offset below the resolution");
        assert_eq!(e.kind(), ErrorKind::Precision);
        assert_eq!(e.stage(), Some(Stage::Manifold));
        assert_eq!(
            e.to_string(),
            "stage 'manifold' failed: offset below the resolution"
        );
        let e = Error::internal(Stage::Contours, "boundary walk found no next edge");
        assert_eq!(e.kind().as_str(), "internal");
        assert_eq!(
            e.to_string(),
            "stage 'contours' failed: internal error: boundary walk found no next edge"
        );
    }
}
