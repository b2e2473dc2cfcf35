//! Errors of the compiler: every model error names the file, the line and column, the field and
//! what is wrong with it.

use std::fmt;

/// A problem with a model file, located in the source.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub file: String,
    /// 1-based line; 0 when the position is unknown.
    pub line: usize,
    /// 1-based column; 0 when the position is unknown.
    pub column: usize,
    /// The field, as a path into the document (`links[2].mass`); empty for the whole file.
    pub field: String,
    pub message: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ModelError {}

/// Any failure of the compiler.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{model}: code generation failed: {message}")]
    Generate { model: String, message: String },
}
