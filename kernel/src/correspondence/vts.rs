//! The `.vts` ground-truth correspondence files.
//!
//! A `.vts` file is plain text with one **1-based** vertex index per line; line `k` names
//! the vertex of the mesh that corresponds to point `k` of a hidden template (FAUST_r,
//! SCAPE_r, TOSCA_r, SMAL_r; digest §5 and `shared/data/SOURCES.md`). Two shapes of one
//! set are matched point by point: `vts1[k] ↔ vts2[k]`. A `.sym.vts` file sends the same
//! template points to their left/right mirror positions.
//!
//! [`parse_vts`] returns the indices made 0-based, in line order.
//!
//! Accepted: `\n` or `\r\n` line ends (or a missing final one), spaces and tabs around the
//! number, blank lines (skipped, anywhere), and a leading UTF-8 byte-order mark. Rejected:
//! anything else on a line (signs, decimals, two numbers), the index 0, and indices
//! larger than the vertex count. Errors are [`Error::InvalidParameter`] with a message
//! naming the problem (the kernel's error enum has no `.vts` format to name in a
//! [`Error::Parse`]).

use crate::error::{Error, Result};
use alloc::vec::Vec;

/// Parses a `.vts` file (`bytes`) into 0-based vertex indices, one per non-blank line, and
/// checks each against `n_vertices` (the vertex count of the mesh the file belongs to;
/// pass `usize::MAX` to skip the check).
///
/// Errors ([`Error::InvalidParameter`]): a line that is not a single unsigned decimal
/// integer, an index of 0 (the format is 1-based), an index above `n_vertices`, or a file
/// with no index at all; [`Error::OutOfMemory`].
pub fn parse_vts(bytes: &[u8], n_vertices: usize) -> Result<Vec<usize>> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let lines = bytes.iter().filter(|&&c| c == b'\n').count() + 1;
    let mut out = Vec::new();
    out.try_reserve_exact(lines)?;
    for line in bytes.split(|&c| c == b'\n') {
        let t = line.trim_ascii();
        if t.is_empty() {
            continue;
        }
        if !t.iter().all(u8::is_ascii_digit) {
            return Err(Error::InvalidParameter {
                what: "vts: a line is not a single unsigned integer vertex index",
            });
        }
        let mut value: usize = 0;
        for &c in t {
            value = value
                .checked_mul(10)
                .and_then(|v| v.checked_add((c - b'0') as usize))
                .ok_or(Error::InvalidParameter {
                    what: "vts: a vertex index is larger than the mesh's vertex count",
                })?;
        }
        if value == 0 {
            return Err(Error::InvalidParameter {
                what: "vts: a vertex index is 0 (the format is 1-based)",
            });
        }
        if value > n_vertices {
            return Err(Error::InvalidParameter {
                what: "vts: a vertex index is larger than the mesh's vertex count",
            });
        }
        out.push(value - 1);
    }
    if out.is_empty() {
        return Err(Error::InvalidParameter {
            what: "vts: the file holds no vertex index",
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_one_based_lines() {
        assert_eq!(
            parse_vts(b"4434\n1172\n1897\n", 5000).unwrap(),
            [4433, 1171, 1896]
        );
        // CRLF, padding, tabs, blank lines, no final newline, BOM.
        let v = parse_vts(b"\xEF\xBB\xBF  3\r\n\t1 \r\n\r\n\n2", 3).unwrap();
        assert_eq!(v, [2, 0, 1]);
        assert_eq!(parse_vts(b"5000\n", 5000).unwrap(), [4999]);
        assert_eq!(parse_vts(b"0012\n", usize::MAX).unwrap(), [11]);
    }

    #[test]
    fn bad_lines_are_errors() {
        let msg = |b: &[u8], n| match parse_vts(b, n) {
            Err(Error::InvalidParameter { what }) => what,
            other => panic!("{other:?}"),
        };
        assert!(msg(b"1\n0\n", 9).contains("is 0"));
        assert!(msg(b"1\n10\n", 9).contains("larger"));
        assert!(msg(b"1\n99999999999999999999999999\n", usize::MAX).contains("larger"));
        assert!(msg(b"1\n-3\n", 9).contains("not a single"));
        assert!(msg(b"1 2\n", 9).contains("not a single"));
        assert!(msg(b"2.0\n", 9).contains("not a single"));
        assert!(msg(b"x\n", 9).contains("not a single"));
        assert!(msg(b"", 9).contains("no vertex"));
        assert!(msg(b"\r\n \n", 9).contains("no vertex"));
        assert!(msg(b"1\n", 0).contains("larger"));
    }
}
