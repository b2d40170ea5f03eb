//! `libduofm`: duofm as a C library (`include/duofm.h`; README.md gives the ownership
//! rules, the error codes and a quick start).
//!
//! The verbs of the command line over opaque handles and caller-owned buffers:
//! - [`mesh`]: `duofm_mesh`, a mesh read from a file or given as arrays;
//! - [`operators`]: `duofm_shape`, a mesh's operators and spectra (`duofm operators`,
//!   `duofm spectrum`: the `.npz` arrays);
//! - [`model`]: `duofm_model`, the shipped model or a `.safetensors` file, and the
//!   network's features (`duofm features`);
//! - [`matching`]: `duofm_match`, a pair matched as `duofm match` matches it, its map and
//!   health report;
//! - [`error`]: the status codes, the thread-local message and the panic guard;
//! - [`buffers`]: the checks on every pointer and length C hands in.
//!
//! Every entry point returns an `int` status (0 or a negative `DUOFM_ERR_*`) and never
//! unwinds into C.
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod buffers;
pub mod error;
pub mod matching;
pub mod mesh;
pub mod model;
pub mod operators;

use error::{last_error, last_error_ptr, Status};
use std::ffi::{c_char, c_int};

/// The library's version, `MAJOR.MINOR.PATCH` (NUL-terminated).
const VERSION: &[u8] = concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes();

/// The library's version as a static string.
#[no_mangle]
pub extern "C" fn duofm_version() -> *const c_char {
    VERSION.as_ptr().cast()
}

/// The C name of a status code (`"DUOFM_ERR_PARSE"`), or `"DUOFM_ERR_UNKNOWN"`; a static
/// string.
#[no_mangle]
pub extern "C" fn duofm_status_name(status: c_int) -> *const c_char {
    let name: &'static [u8] =
        Status::from_code(status).map_or(b"DUOFM_ERR_UNKNOWN\0", |s| s.name());
    name.as_ptr().cast()
}

/// This thread's last error message (`""` after a successful call); valid until the next
/// `duofm_*` call other than the `_free` functions on this thread. Never NULL.
#[no_mangle]
pub extern "C" fn duofm_last_error() -> *const c_char {
    last_error_ptr()
}

/// Copies this thread's last error message into `buf` (string size-query convention;
/// does not change the message).
///
/// # Safety
/// `buf` is NULL or holds `len` bytes; `needed` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn duofm_error_message(
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> c_int {
    let copy = || {
        // SAFETY: the caller's contract.
        unsafe { buffers::copy_str(&last_error(), buf, len, needed, "message") }
    };
    // Not `guard`: the message is kept, and a failure here reports only its status.
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(copy)) {
        Ok(Ok(())) => Status::Ok as c_int,
        Ok(Err(e)) => e.status as c_int,
        Err(_) => Status::Panic as c_int,
    }
}

#[cfg(test)]
#[path = "../tests/ffi.rs"]
mod tests;
