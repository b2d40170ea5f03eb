//! Status codes, the thread-local error message and the FFI guard.
//!
//! Every entry point runs its body through [`guard`]: the thread's message is cleared, the
//! body runs under `catch_unwind`, and a failure (an [`Error`] or a caught panic) becomes a
//! negative status with its message stored for `duofm_last_error`/`duofm_error_message`.
//! No panic ever unwinds into C.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The status codes of `duofm.h` (`DUOFM_OK` and the `DUOFM_ERR_*` values).
#[repr(i32)]
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// Success.
    Ok = 0,
    /// A required pointer argument is NULL.
    Null = -1,
    /// An argument is out of range or inconsistent (a face index, a length, an option).
    Invalid = -2,
    /// A file could not be read.
    Io = -3,
    /// A mesh file could not be parsed (including out-of-range indices in the file).
    Parse = -4,
    /// The caller's buffer is shorter than the result; the needed size is reported.
    BufferTooSmall = -5,
    /// The mesh cannot be used for the request (nothing left after clean-up, zero area,
    /// too few vertices to match, no eigenpairs).
    Mesh = -6,
    /// The model is not a DiffusionNet this library can run, or does not fit WKS input.
    Model = -7,
    /// A numerical step failed (eigensolver, factorisation, non-finite result).
    Compute = -8,
    /// A Rust panic was caught at the boundary (a bug in duofm).
    Panic = -99,
}

impl Status {
    /// Every status, for `duofm_status_name` and the tests.
    pub const ALL: [Status; 10] = [
        Status::Ok,
        Status::Null,
        Status::Invalid,
        Status::Io,
        Status::Parse,
        Status::BufferTooSmall,
        Status::Mesh,
        Status::Model,
        Status::Compute,
        Status::Panic,
    ];

    /// The status of a C return value, if it is one.
    pub fn from_code(code: c_int) -> Option<Status> {
        Status::ALL.into_iter().find(|s| *s as c_int == code)
    }

    /// The C name of the status (a static, NUL-terminated string).
    pub fn name(self) -> &'static [u8] {
        match self {
            Status::Ok => b"DUOFM_OK\0",
            Status::Null => b"DUOFM_ERR_NULL\0",
            Status::Invalid => b"DUOFM_ERR_INVALID\0",
            Status::Io => b"DUOFM_ERR_IO\0",
            Status::Parse => b"DUOFM_ERR_PARSE\0",
            Status::BufferTooSmall => b"DUOFM_ERR_BUFFER_TOO_SMALL\0",
            Status::Mesh => b"DUOFM_ERR_MESH\0",
            Status::Model => b"DUOFM_ERR_MODEL\0",
            Status::Compute => b"DUOFM_ERR_COMPUTE\0",
            Status::Panic => b"DUOFM_ERR_PANIC\0",
        }
    }
}

/// A failed call: its status and its one-line message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The (negative) status returned to C.
    pub status: Status,
    /// The message `duofm_last_error` gives.
    pub message: String,
}

impl Error {
    /// An error with `status` and `message`.
    pub fn new(status: Status, message: impl Into<String>) -> Error {
        Error {
            status,
            message: message.into(),
        }
    }

    /// `DUOFM_ERR_NULL` naming the argument.
    pub fn null(what: &str) -> Error {
        Error::new(Status::Null, format!("{what} is NULL"))
    }

    /// `DUOFM_ERR_INVALID`.
    pub fn invalid(message: impl Into<String>) -> Error {
        Error::new(Status::Invalid, message)
    }

    /// A kernel error met while computing (operators, spectra, features), classified:
    /// unusable geometry is `Mesh`, a solver failure `Compute`, a bad parameter `Invalid`.
    pub fn kernel(e: duofm_kernel::Error, name: &str) -> Error {
        use duofm_kernel::Error as K;
        let status = match e {
            K::EmptyMesh | K::Degenerate { .. } => Status::Mesh,
            K::InvalidParameter { .. } | K::ShapeMismatch { .. } | K::LimitExceeded { .. } => {
                Status::Invalid
            }
            _ => Status::Compute,
        };
        Error::new(status, format!("{name}: {e}"))
    }
}

/// What a fallible body returns.
pub type Result<T> = std::result::Result<T, Error>;

thread_local! {
    /// This thread's last message (empty after a successful call).
    static LAST: RefCell<CString> = RefCell::new(CString::default());
}

/// Stores `message` as this thread's last error (interior NULs become spaces).
pub fn set_last_error(message: &str) {
    let bytes: Vec<u8> = message
        .bytes()
        .map(|b| if b == 0 { b' ' } else { b })
        .collect();
    let c = CString::new(bytes).unwrap_or_default();
    LAST.with(|l| *l.borrow_mut() = c);
}

/// Clears this thread's last error.
pub fn clear_last_error() {
    LAST.with(|l| {
        let mut l = l.borrow_mut();
        if !l.as_bytes().is_empty() {
            *l = CString::default();
        }
    });
}

/// A pointer to this thread's last message, valid until the next call that sets or
/// clears it on this thread.
pub fn last_error_ptr() -> *const c_char {
    LAST.with(|l| l.borrow().as_ptr())
}

/// A copy of this thread's last message.
pub fn last_error() -> String {
    LAST.with(|l| l.borrow().to_string_lossy().into_owned())
}

/// The text of a panic's payload.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// Runs an entry point's body: clears the thread's message, catches any panic, and turns
/// the outcome into a status (module docs).
pub fn guard(body: impl FnOnce() -> Result<()>) -> c_int {
    clear_last_error();
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => Status::Ok as c_int,
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.status as c_int
        }
        Err(p) => {
            set_last_error(&format!(
                "internal error (a bug in duofm, please report it): {}",
                panic_text(p.as_ref())
            ));
            Status::Panic as c_int
        }
    }
}

/// Runs a `_free` function's body: no status, no message, and no panic escapes.
pub fn guard_free(body: impl FnOnce()) {
    let _ = catch_unwind(AssertUnwindSafe(body));
}
