//! One error type for everything a user can get wrong: it names the file, the line and column
//! where they are known, and what was expected. Nothing in octoray panics on bad input.

use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    pub file: Option<PathBuf>,
    pub line: Option<usize>,
    pub col: Option<usize>,
    pub msg: String,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error with no file attached (bad command-line value, for instance).
    pub fn msg(msg: impl Into<String>) -> Self {
        Error { file: None, line: None, col: None, msg: msg.into() }
    }
    /// An error about a whole file (missing, unreadable, corrupt).
    pub fn file(file: impl AsRef<Path>, msg: impl Into<String>) -> Self {
        Error { file: Some(file.as_ref().to_path_buf()), line: None, col: None, msg: msg.into() }
    }
    /// An error at a line (1-based) and, where the parser knows it, a column (1-based).
    pub fn at(file: impl AsRef<Path>, line: usize, col: Option<usize>, msg: impl Into<String>) -> Self {
        Error { file: Some(file.as_ref().to_path_buf()), line: Some(line), col, msg: msg.into() }
    }
    /// Attach a file to an error that has none yet.
    pub fn in_file(mut self, file: impl AsRef<Path>) -> Self {
        if self.file.is_none() {
            self.file = Some(file.as_ref().to_path_buf());
        }
        self
    }
    pub fn io(file: impl AsRef<Path>, e: &std::io::Error) -> Self {
        let what = match e.kind() {
            std::io::ErrorKind::NotFound => "file not found".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            _ => e.to_string(),
        };
        Error::file(file, what)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.display())?;
            if let Some(line) = self.line {
                write!(f, ":{line}")?;
                if let Some(col) = self.col {
                    write!(f, ":{col}")?;
                }
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", self.msg)
    }
}

impl std::error::Error for Error {}

/// 1-based (line, column) of a byte offset in `src`; the column counts characters.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = src[line_start..offset].chars().count() + 1;
    (line, col)
}

impl From<octoray_intersect::BuildError> for Error {
    fn from(e: octoray_intersect::BuildError) -> Self {
        Error::msg(e.message())
    }
}
