//! The kernel's single error type.
//!
//! Every public function whose outcome depends on its input returns [`Result`]. The enum
//! carries only numbers and `&'static str`, so it needs no allocation and formats the same
//! way in `no_std` (through [`core::fmt::Display`]).

use core::fmt;

/// The file formats the kernel reads and writes; used to say where a parse error happened.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Format {
    /// Object File Format (`.off`).
    Off,
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// Stanford polygon format (`.ply`), ASCII or binary.
    Ply,
    /// Stereolithography (`.stl`), ASCII or binary.
    Stl,
    /// NumPy array (`.npy`).
    Npy,
    /// NumPy archive (`.npz`, a ZIP of `.npy` members).
    Npz,
    /// Hugging Face safetensors (`.safetensors`).
    Safetensors,
}

impl Format {
    /// The usual lower-case name of the format.
    pub fn name(self) -> &'static str {
        match self {
            Format::Off => "OFF",
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Npy => "NPY",
            Format::Npz => "NPZ",
            Format::Safetensors => "safetensors",
        }
    }
}

/// What went wrong while parsing.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// The input ended before the data its header announced.
    UnexpectedEof,
    /// The header is missing or malformed.
    BadHeader,
    /// A token that should be a number is not one.
    BadNumber,
    /// A face has fewer than three vertices.
    FaceTooSmall,
    /// A feature of the format that this reader does not support.
    Unsupported(&'static str),
    /// The data is inconsistent with itself (the string says how).
    Invalid(&'static str),
}

/// The kernel's error type.
#[non_exhaustive]
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Error {
    /// A file could not be parsed. `line` is 1-based for text formats and is the byte
    /// offset for binary ones (see `binary`).
    Parse {
        /// Which format was being read.
        format: Format,
        /// 1-based line (text) or byte offset (binary) where the problem was seen.
        line: usize,
        /// Whether `line` is a byte offset.
        binary: bool,
        /// What the problem is.
        kind: ParseErrorKind,
    },
    /// The file format could not be recognised from its name or content.
    UnknownFormat,
    /// The input announces or needs more than a caller-set limit allows.
    LimitExceeded {
        /// What was counted ("vertices", "faces", "bytes").
        what: &'static str,
        /// The limit in force.
        limit: usize,
        /// How many the input asked for.
        requested: usize,
    },
    /// A face refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Face index (0-based, in the file's face order).
        face: usize,
        /// The offending index as written in the file (after making it 0-based).
        index: i64,
        /// Number of vertices in the mesh.
        n_vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    NonFinite {
        /// The vertex (0-based, file order).
        vertex: usize,
    },
    /// The mesh has no (non-degenerate) triangle left.
    EmptyMesh,
    /// The geometry is too degenerate for the requested quantity.
    Degenerate {
        /// What could not be computed.
        what: &'static str,
        /// The element (vertex or face) where it was detected.
        index: usize,
    },
    /// Two inputs do not have compatible sizes.
    ShapeMismatch {
        /// What was being checked.
        what: &'static str,
        /// The size that was expected.
        expected: usize,
        /// The size that was given.
        got: usize,
    },
    /// A memory allocation failed or would exceed the caller's bound.
    OutOfMemory,
    /// A factorisation met a zero (or non-finite) pivot: the matrix is singular or not
    /// definite at that step.
    SingularPivot {
        /// The pivot (0-based, in the factorisation's elimination order).
        pivot: usize,
    },
    /// A factorisation that must be positive definite met a non-positive pivot.
    NotPositiveDefinite {
        /// The pivot (0-based, in elimination order).
        pivot: usize,
    },
    /// An iterative solver stopped at its iteration cap before converging.
    NoConvergence {
        /// How many results were asked for.
        wanted: usize,
        /// How many had converged.
        converged: usize,
        /// Iterations (restarts) spent.
        iterations: usize,
    },
    /// A parameter is outside its valid range (the string says which and why).
    InvalidParameter {
        /// What is wrong.
        what: &'static str,
    },
    /// A value that must be finite is not (the string names the quantity).
    NonFiniteResult {
        /// The quantity that came out non-finite.
        what: &'static str,
    },
}

/// Shorthand for `core::result::Result<T, duofm_kernel::Error>`.
pub type Result<T> = core::result::Result<T, Error>;

impl fmt::Display for ParseErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseErrorKind::UnexpectedEof => f.write_str("unexpected end of file"),
            ParseErrorKind::BadHeader => f.write_str("malformed or missing header"),
            ParseErrorKind::BadNumber => f.write_str("expected a number"),
            ParseErrorKind::FaceTooSmall => f.write_str("a face has fewer than 3 vertices"),
            ParseErrorKind::Unsupported(s) => write!(f, "unsupported: {s}"),
            ParseErrorKind::Invalid(s) => write!(f, "invalid data: {s}"),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Parse {
                format,
                line,
                binary,
                kind,
            } => {
                if binary {
                    write!(f, "{} parse error at byte {line}: {kind}", format.name())
                } else {
                    write!(f, "{} parse error at line {line}: {kind}", format.name())
                }
            }
            Error::UnknownFormat => f.write_str(
                "unknown mesh format (expected .off, .obj, .ply or .stl, or recognisable content)",
            ),
            Error::LimitExceeded {
                what,
                limit,
                requested,
            } => write!(
                f,
                "input needs {requested} {what}, over the limit of {limit}"
            ),
            Error::IndexOutOfRange {
                face,
                index,
                n_vertices,
            } => write!(
                f,
                "face {face} refers to vertex {index}, but the mesh has {n_vertices} vertices"
            ),
            Error::NonFinite { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            Error::EmptyMesh => f.write_str("the mesh has no non-degenerate triangle"),
            Error::Degenerate { what, index } => {
                write!(
                    f,
                    "degenerate geometry: cannot compute {what} (at element {index})"
                )
            }
            Error::ShapeMismatch {
                what,
                expected,
                got,
            } => write!(
                f,
                "size mismatch for {what}: expected {expected}, got {got}"
            ),
            Error::OutOfMemory => f.write_str("out of memory"),
            Error::NonFiniteResult { what } => write!(f, "{what} came out NaN or infinite"),
            Error::SingularPivot { pivot } => {
                write!(f, "factorisation failed: zero or non-finite pivot at step {pivot}")
            }
            Error::NotPositiveDefinite { pivot } => write!(
                f,
                "factorisation failed: the matrix is not positive definite (pivot {pivot})"
            ),
            Error::NoConvergence {
                wanted,
                converged,
                iterations,
            } => write!(
                f,
                "no convergence: {converged} of {wanted} wanted results after {iterations} iterations"
            ),
            Error::InvalidParameter { what } => write!(f, "invalid parameter: {what}"),
        }
    }
}

impl core::error::Error for Error {}

impl From<alloc::collections::TryReserveError> for Error {
    fn from(_: alloc::collections::TryReserveError) -> Self {
        Error::OutOfMemory
    }
}
