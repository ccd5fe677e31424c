//! One error type for the whole engine. Every variant carries the data a user needs to find the problem
//! (file, line, frame, joint); the CLI prints it on one line and exits 2, the Python bindings map each variant
//! once to an exception class (issue 4).

use std::path::PathBuf;

/// Where in an input something went wrong. `line` is 1-based; `frame` is the 0-based input row.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    pub path: Option<PathBuf>,
    pub line: Option<usize>,
    pub frame: Option<usize>,
    pub column: Option<String>,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        if let Some(p) = &self.path {
            parts.push(one_line(&p.display().to_string()));
        }
        if let Some(l) = self.line {
            parts.push(format!("line {l}"));
        }
        if let Some(fr) = self.frame {
            parts.push(format!("frame {fr}"));
        }
        if let Some(c) = &self.column {
            parts.push(format!("column {}", shown(c)));
        }
        if parts.is_empty() {
            write!(f, "<input>")
        } else {
            write!(f, "{}", parts.join(", "))
        }
    }
}

impl Location {
    pub fn line(line: usize) -> Self {
        Location {
            line: Some(line),
            ..Default::default()
        }
    }
    pub fn frame(frame: usize) -> Self {
        Location {
            frame: Some(frame),
            ..Default::default()
        }
    }
    pub fn with_column(mut self, c: impl Into<String>) -> Self {
        self.column = Some(c.into());
        self
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened or read. `NotFound` becomes Python's `FileNotFoundError`.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    /// The bytes are not a take of the expected layout.
    #[error("{at}: {message}")]
    TakeFormat { at: Location, message: String },

    /// The take parsed but cannot be used (no foot joints, nothing tracked, one frame, ...).
    #[error("{at}: {message}")]
    TakeContent { at: Location, message: String },

    /// A number that is not finite, or outside any plausible range for a body in metres.
    #[error("{at}: {message}")]
    BadValue { at: Location, message: String },

    /// The file's extension and content match no reader.
    #[error("{}: unknown take format ({hint})", path.display())]
    UnknownFormat { path: PathBuf, hint: String },

    /// A model file that is corrupt, of another version, or lacks what was asked of it.
    #[error("{at}: {message}")]
    Model { at: Location, message: String },

    /// A labels file (the `detect` CSV contract) that does not match its take.
    #[error("{at}: {message}")]
    Labels { at: Location, message: String },

    /// Arrays or settings of the wrong shape or range given through the API.
    #[error("{0}")]
    InvalidArgument(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn format(at: Location, message: impl Into<String>) -> Self {
        Error::TakeFormat {
            at,
            message: message.into(),
        }
    }
    pub fn content(at: Location, message: impl Into<String>) -> Self {
        Error::TakeContent {
            at,
            message: message.into(),
        }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// Attach a file path to an error that was raised while parsing bytes (readers parse `&[u8]` and do not
    /// know their file; the caller adds it once).
    pub fn in_file(self, path: &std::path::Path) -> Self {
        let set = |mut at: Location| {
            if at.path.is_none() {
                at.path = Some(path.to_path_buf());
            }
            at
        };
        match self {
            Error::TakeFormat { at, message } => Error::TakeFormat {
                at: set(at),
                message,
            },
            Error::TakeContent { at, message } => Error::TakeContent {
                at: set(at),
                message,
            },
            Error::BadValue { at, message } => Error::BadValue {
                at: set(at),
                message,
            },
            Error::Model { at, message } => Error::Model {
                at: set(at),
                message,
            },
            Error::Labels { at, message } => Error::Labels {
                at: set(at),
                message,
            },
            other => other,
        }
    }
}

/// Input text quoted in a message: control characters escaped (a CSV cell may hold a quoted newline, and the CLI
/// promises one line) and anything past 40 characters cut with an ellipsis (a whole frame line is no help).
pub fn shown(s: &str) -> String {
    const MAX: usize = 40;
    let mut out = one_line(&s.chars().take(MAX).collect::<String>());
    if s.chars().nth(MAX).is_some() {
        out.push('…');
    }
    out
}

/// `s` with control characters (newlines above all) escaped, so that a message built from it stays one line.
pub fn one_line(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A serde_json error's message without its " at line L column C" tail (the location goes into [`Location`]),
/// on one line.
pub fn json_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    one_line(s.strip_suffix(&tail).unwrap_or(&s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_input_stays_on_one_line() {
        assert_eq!(shown("abc"), "abc");
        assert_eq!(shown("a\nb\r"), "a\\nb\\r");
        let long = "x".repeat(50);
        assert_eq!(shown(&long), format!("{}…", "x".repeat(40)));
        // Cut on characters, not bytes.
        assert_eq!(shown(&"é".repeat(41)), format!("{}…", "é".repeat(40)));
        let e = serde_json::from_str::<serde_json::Value>("[1,").unwrap_err();
        assert_eq!(json_message(&e), "EOF while parsing a value");
    }
}
