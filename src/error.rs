//! Typed errors of the library.
//!
//! Readers return a [`FormatError`] (they see bytes, not paths); [`crate::io::read`]
//! attaches the path and turns it into an [`Error`]. Every [`Error`] names the file it
//! is about and maps to one report `error.kind` through [`Error::kind`].

use std::fmt;
use std::path::{Path, PathBuf};

pub use crate::config::ConfigError;

/// `Result` with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The report's `error.kind`: what sort of failure a file had.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// The file could not be read or an output could not be written.
    Io,
    /// The bytes are not a well-formed mesh file of the format.
    Parse,
    /// The file is well-formed but the mesh it describes is unusable (an index out of
    /// range, a non-finite coordinate, no faces).
    InvalidMesh,
    /// A numerical method failed (a factorization, a non-finite iterate).
    Numerical,
    /// The per-file `--timeout` ran out.
    Timeout,
    /// A bug in meshfix (a caught panic). Please report it with the file.
    Internal,
    /// The batch was stopped by a signal (Ctrl-C, SIGTERM) while this file was being
    /// processed: its results are unknown (an output it wrote is listed, unchecked).
    Interrupted,
    /// A usage error ([`Error::InvalidConfig`]): fatal for the whole run (exit code
    /// 2), so it never appears as a file's `error.kind`.
    Usage,
}

impl ErrorKind {
    /// The report spelling of the kind (`"invalid_mesh"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorKind::Io => "io",
            ErrorKind::Parse => "parse",
            ErrorKind::InvalidMesh => "invalid_mesh",
            ErrorKind::Numerical => "numerical",
            ErrorKind::Timeout => "timeout",
            ErrorKind::Internal => "internal",
            ErrorKind::Interrupted => "interrupted",
            ErrorKind::Usage => "usage",
        }
    }
}

/// A problem a reader found in the bytes of a mesh file, with its location where known.
///
/// `kind` is [`ErrorKind::Parse`] or [`ErrorKind::InvalidMesh`]. `line` is 1-based (text
/// formats); `offset` is a byte offset from the start of the file (binary formats, or
/// the start of the offending line).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FormatError {
    /// [`ErrorKind::Parse`] or [`ErrorKind::InvalidMesh`].
    pub kind: ErrorKind,
    /// What is wrong, in words a user can act on.
    pub message: String,
    /// 1-based line number, for text formats.
    pub line: Option<u64>,
    /// Byte offset from the start of the file.
    pub offset: Option<u64>,
}

impl FormatError {
    /// A malformed file: fix or re-export it.
    pub fn parse(message: impl Into<String>) -> Self {
        FormatError {
            kind: ErrorKind::Parse,
            message: message.into(),
            line: None,
            offset: None,
        }
    }

    /// A well-formed file describing an unusable mesh.
    pub fn invalid(message: impl Into<String>) -> Self {
        FormatError {
            kind: ErrorKind::InvalidMesh,
            message: message.into(),
            line: None,
            offset: None,
        }
    }

    /// The same error, located at 1-based `line`.
    pub fn at_line(mut self, line: u64) -> Self {
        self.line = Some(line);
        self
    }

    /// The same error, located at byte `offset`.
    pub fn at_offset(mut self, offset: u64) -> Self {
        self.offset = Some(offset);
        self
    }
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.offset) {
            (Some(l), _) => write!(f, "line {l}: {}", self.message),
            (None, Some(o)) => write!(f, "byte {o}: {}", self.message),
            (None, None) => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for FormatError {}

/// A coordinate of a mesh that a writer would store as a non-finite number
/// ([`crate::io::representable`]): a non-finite `f64` (no format holds it), or, for
/// STL, a finite one beyond single precision (`|x|` over `f32::MAX` ≈ 3.4e38 rounds
/// to ±inf, IEEE 754 §4.3). A written file then holds a vertex at infinity that
/// every reader, meshfix's own included, rejects.
#[derive(Clone, Debug, PartialEq)]
pub struct Unrepresentable {
    /// The vertex (0-based, in the mesh given to the writer).
    pub vertex: usize,
    /// Its offending coordinate.
    pub value: f64,
    /// The format it was to be written as.
    pub format: crate::io::Format,
}

impl fmt::Display for Unrepresentable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (vertex, value) = (self.vertex, self.value);
        if !value.is_finite() {
            return write!(
                f,
                "vertex {vertex} has a non-finite coordinate ({value}), which no mesh \
                 format stores"
            );
        }
        write!(
            f,
            "vertex {vertex} has the coordinate {value:e}, beyond single precision \
             (|x| > {:e}): {} stores f32 and would write it as {}inf; PLY, OBJ and OFF \
             keep double precision (--format ply)",
            f32::MAX,
            self.format.extension().to_ascii_uppercase(),
            if value < 0.0 { "-" } else { "" },
        )
    }
}

impl std::error::Error for Unrepresentable {}

/// The library's error: always names the file it is about (except
/// [`Error::InvalidConfig`], which is about the whole run).
///
/// An error with a cause (an I/O error, a reader's [`FormatError`]) returns the cause
/// from [`std::error::Error::source`] and does not repeat it in its own `Display`
/// (Rust API guidelines C-GOOD-ERR), so that printing the chain (`anyhow`'s `{:#}`)
/// shows the cause once; [`Error::message`] is the whole chain in one line, as the
/// report's `error.message` shows it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading an input or writing an output failed. Check the path and permissions.
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a mesh meshfix can read (see the message and location), or the
    /// mesh in it is unusable. Re-export it from the program that made it.
    #[error("{}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong and where.
        #[source]
        source: FormatError,
    },
    /// The file's extension is not one of .obj .ply .stl .off .gltf .glb .3mf.
    #[error("{}: unsupported file extension (expected .obj, .ply, .stl, .off, .gltf, .glb or .3mf)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// An output mesh has a coordinate its format cannot store ([`Unrepresentable`]):
    /// nothing was written. Write a format that keeps it (PLY, OBJ or OFF keep
    /// double precision), or fix the input whose flow went that far.
    #[error("{}: not written", path.display())]
    Unrepresentable {
        /// The output file.
        path: PathBuf,
        /// Which vertex, which coordinate, which format.
        #[source]
        source: Unrepresentable,
    },
    /// An output would overwrite an input. Choose another `--out` folder.
    #[error("{}: refusing to overwrite an input file", path.display())]
    WouldOverwriteInput {
        /// The output path that is also an input.
        path: PathBuf,
    },
    /// The per-file `--timeout` ran out. Raise it, or leave it unset.
    #[error("{}: timed out after {secs} s (--timeout)", path.display())]
    Timeout {
        /// The file.
        path: PathBuf,
        /// The limit that ran out.
        secs: f64,
    },
    /// A numerical method failed on this mesh.
    #[error("{}: {message}", path.display())]
    Numerical {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The flow could not start on this mesh (no face left after cleaning, zero area,
    /// a non-finite coordinate): the message says which. Such a mesh has nothing a
    /// flow can repair; fix the file.
    #[error("{}", path.display())]
    Flow {
        /// The file.
        path: PathBuf,
        /// Why the flow could not start.
        #[source]
        source: crate::flow::FlowError,
    },
    /// No solid mesh could be written for this mesh (`--export-solid`): it has no
    /// solid (open, inconsistently oriented), or a contact or a precision case the
    /// construction does not handle yet; the message says which. The file's other
    /// results stand.
    #[error("{}: no solid mesh written: {message}", path.display())]
    NoSolid {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A bug in meshfix (a panic caught while processing the file). Please report it.
    #[error("{}: internal error: {message}", path.display())]
    Internal {
        /// The file.
        path: PathBuf,
        /// The panic message.
        message: String,
    },
    /// The configuration was rejected before any work (a usage error: exit code 2).
    /// The message names the option; fix it as the [`ConfigError`] variant says.
    #[error(transparent)]
    InvalidConfig(#[from] ConfigError),
    /// The batch was stopped by a signal and its outputs were written by
    /// [`crate::pipeline::interrupt`] (the run's result; never a file's error).
    #[error("the batch was interrupted")]
    Interrupted,
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), source }
    }

    /// A reader's error on `path`.
    pub fn format(path: &Path, source: FormatError) -> Self {
        Error::Format { path: path.to_path_buf(), source }
    }

    /// The report `error.kind` of this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Io { .. }
            | Error::WouldOverwriteInput { .. }
            | Error::Unrepresentable { .. } => ErrorKind::Io,
            Error::Format { source, .. } => source.kind,
            Error::UnsupportedFormat { .. } => ErrorKind::Parse,
            Error::Timeout { .. } => ErrorKind::Timeout,
            Error::Numerical { .. } => ErrorKind::Numerical,
            Error::Flow { .. } | Error::NoSolid { .. } => ErrorKind::InvalidMesh,
            Error::Internal { .. } => ErrorKind::Internal,
            Error::InvalidConfig(_) => ErrorKind::Usage,
            Error::Interrupted => ErrorKind::Interrupted,
        }
    }

    /// The whole message on one line: this error and its causes joined by `": "`
    /// (`"mesh.obj: line 3: …"`, `"r.json: No such file or directory (os error 2)"`).
    pub fn message(&self) -> String {
        let mut message = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            message.push_str(": ");
            message.push_str(&c.to_string());
            cause = c.source();
        }
        message
    }

    /// Whether this is a write to a closed pipe (`meshfix … | head`).
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
    }

    /// The 1-based line the error is at, where known.
    pub fn line(&self) -> Option<u64> {
        match self {
            Error::Format { source, .. } => source.line,
            _ => None,
        }
    }

    /// The byte offset the error is at, where known.
    pub fn offset(&self) -> Option<u64> {
        match self {
            Error::Format { source, .. } => source.offset,
            _ => None,
        }
    }
}
