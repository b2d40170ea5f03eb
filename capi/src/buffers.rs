//! Checked access to what C hands in: handles, input arrays, output buffers, strings and
//! paths. Every pointer is checked for NULL and every length against what it must hold;
//! a result is written only when the whole of it fits.

use crate::error::{Error, Result, Status};
use std::ffi::{c_char, CStr};
use std::path::PathBuf;

/// The object behind a handle (`what` names the argument in the NULL message).
///
/// # Safety
/// `p` is NULL or a pointer this library returned and that has not been freed.
pub unsafe fn handle<'a, T>(p: *const T, what: &str) -> Result<&'a T> {
    // SAFETY: non-NULL handles come from `Box::into_raw` and are alive (the caller's
    // contract).
    unsafe { p.as_ref() }.ok_or_else(|| Error::null(what))
}

/// Writes a new handle to `out` (`*out` is set to NULL first, so a failed call leaves it
/// NULL).
///
/// # Safety
/// `out` is NULL or valid for one pointer-sized write.
pub unsafe fn put_handle<T>(
    out: *mut *mut T,
    what: &str,
    make: impl FnOnce() -> Result<T>,
) -> Result<()> {
    if out.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: `out` is non-NULL and writable (the caller's contract).
    unsafe { *out = std::ptr::null_mut() };
    let value = make()?;
    // SAFETY: as above.
    unsafe { *out = Box::into_raw(Box::new(value)) };
    Ok(())
}

/// Frees a handle made by [`put_handle`] (NULL is accepted).
///
/// # Safety
/// `p` is NULL or a live handle of type `T` from this library, not used afterwards.
pub unsafe fn free_handle<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: `p` came from `Box::into_raw` and is freed once (the caller's contract).
        drop(unsafe { Box::from_raw(p) });
    }
}

/// `count × width` elements, or `DUOFM_ERR_INVALID` when that overflows memory.
pub fn elements<T>(count: usize, width: usize, what: &str) -> Result<usize> {
    count
        .checked_mul(width)
        .filter(|&n| n.saturating_mul(std::mem::size_of::<T>()) <= isize::MAX as usize)
        .ok_or_else(|| Error::invalid(format!("{what}: {count} × {width} elements is too many")))
}

/// The caller's input array of `len` elements (NULL is accepted when `len` is 0).
///
/// # Safety
/// `p` is NULL or valid for reading `len` elements of `T`.
pub unsafe fn input<'a, T>(p: *const T, len: usize, what: &str) -> Result<&'a [T]> {
    elements::<T>(len, 1, what)?;
    if len == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: non-NULL, `len` readable elements (the caller's contract), size checked.
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// Copies `src` into the caller's buffer `out` of `len` elements: `DUOFM_ERR_BUFFER_TOO_SMALL`
/// (nothing written) when `len < src.len()`, `DUOFM_ERR_NULL` when `out` is NULL and
/// `src` is not empty.
///
/// # Safety
/// `out` is NULL or valid for writing `len` elements of `T`.
pub unsafe fn copy_out<T: Copy>(src: &[T], out: *mut T, len: usize, what: &str) -> Result<()> {
    if len < src.len() {
        return Err(too_small(what, len, src.len()));
    }
    if src.is_empty() {
        return Ok(());
    }
    if out.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: `out` holds at least `src.len()` elements (checked) and cannot overlap our
    // own storage.
    unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), out, src.len()) };
    Ok(())
}

/// The size-query convention of the `needed` functions: `*needed` (when not NULL) is set
/// to `src.len()`; `out == NULL && len == 0` is a query (success, nothing written);
/// otherwise as [`copy_out`].
///
/// # Safety
/// As [`copy_out`]; `needed` is NULL or valid for one write.
pub unsafe fn copy_out_query<T: Copy>(
    src: &[T],
    out: *mut T,
    len: usize,
    needed: *mut usize,
    what: &str,
) -> Result<()> {
    // SAFETY: the caller's contract.
    unsafe { put(needed, src.len()) };
    if out.is_null() && len == 0 {
        return Ok(());
    }
    // SAFETY: the caller's contract.
    unsafe { copy_out(src, out, len, what) }
}

/// Copies `s` with a terminating NUL into `buf` of `len` bytes, under the convention of
/// [`copy_out_query`] (`*needed` counts the NUL).
///
/// # Safety
/// `buf` is NULL or valid for writing `len` bytes; `needed` is NULL or writable.
pub unsafe fn copy_str(
    s: &str,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
    what: &str,
) -> Result<()> {
    let mut bytes: Vec<u8> = s.bytes().map(|b| if b == 0 { b' ' } else { b }).collect();
    bytes.push(0);
    // SAFETY: the caller's contract; `c_char` and `u8` have the same layout.
    unsafe { copy_out_query(&bytes, buf.cast::<u8>(), len, needed, what) }
}

/// Writes `value` to `p` when `p` is not NULL.
///
/// # Safety
/// `p` is NULL or valid for one write.
pub unsafe fn put<T>(p: *mut T, value: T) {
    if !p.is_null() {
        // SAFETY: non-NULL and writable (the caller's contract).
        unsafe { *p = value };
    }
}

/// Writes `value` to the required output `p`.
///
/// # Safety
/// `p` is NULL or valid for one write.
pub unsafe fn put_required<T>(p: *mut T, value: T, what: &str) -> Result<()> {
    if p.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: the caller's contract.
    unsafe { *p = value };
    Ok(())
}

/// `DUOFM_ERR_BUFFER_TOO_SMALL` with the sizes.
pub fn too_small(what: &str, len: usize, needed: usize) -> Error {
    Error::new(
        Status::BufferTooSmall,
        format!("{what}: the buffer holds {len} elements, {needed} are needed"),
    )
}

/// A NUL-terminated path (any bytes on Unix, UTF-8 elsewhere).
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub unsafe fn path(p: *const c_char, what: &str) -> Result<PathBuf> {
    if p.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: non-NULL and NUL-terminated (the caller's contract).
    let c = unsafe { CStr::from_ptr(p) };
    if c.to_bytes().is_empty() {
        return Err(Error::invalid(format!("{what} is an empty string")));
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(PathBuf::from(std::ffi::OsStr::from_bytes(c.to_bytes())))
    }
    #[cfg(not(unix))]
    {
        c.to_str()
            .map(PathBuf::from)
            .map_err(|_| Error::invalid(format!("{what} is not UTF-8")))
    }
}
