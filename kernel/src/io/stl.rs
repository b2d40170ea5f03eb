//! STL reader (ASCII and binary).
//!
//! STL stores every triangle with its own three corners. Corners with bit-identical
//! coordinates are welded into one vertex (in order of first appearance), which recovers
//! the connectivity of meshes exported from indexed formats.
//!
//! Binary layout: 80-byte header, `u32` triangle count, then 50 bytes per triangle
//! (normal, three corners as `f32` little endian, `u16` attribute). A file is taken as
//! binary when its size is exactly `84 + 50·count`; otherwise it must be ASCII
//! (`solid … facet normal … outer loop vertex x y z … endloop endfacet … endsolid`).

use super::lex::{err, parse_f64, tokens, Lines};
use super::{MeshBuilder, ReadLimits, ReadMesh};
use crate::error::{Error, Format, ParseErrorKind, Result};
use alloc::vec::Vec;

const F: Format = Format::Stl;

/// Whether `bytes` has the exact size of a binary STL with the count it announces.
pub(crate) fn looks_binary(bytes: &[u8]) -> bool {
    if bytes.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    84 + 50 * n == bytes.len() as u64
}

/// Reads an STL file.
pub fn read_stl(bytes: &[u8], limits: &ReadLimits) -> Result<ReadMesh> {
    let mut corners: Vec<[f64; 3]> = Vec::new();
    if looks_binary(bytes) {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        MeshBuilder::new(limits).check_counts(0, n)?;
        corners.try_reserve_exact(3 * n)?;
        for t in 0..n {
            let base = 84 + 50 * t + 12;
            for c in 0..3 {
                let mut p = [0.0; 3];
                for (k, x) in p.iter_mut().enumerate() {
                    let o = base + 12 * c + 4 * k;
                    *x = f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
                        as f64;
                }
                corners.push(p);
            }
        }
    } else {
        let head = super::lex::trim_start(bytes);
        if !head.starts_with(b"solid") {
            return Err(Error::Parse {
                format: F,
                line: 0,
                binary: true,
                kind: ParseErrorKind::Invalid(
                    "neither ASCII STL nor a binary STL of consistent size",
                ),
            });
        }
        for (ln, line) in Lines::new(bytes) {
            let mut t = tokens(line);
            if t.next() == Some(b"vertex") {
                let mut p = [0.0; 3];
                for c in &mut p {
                    *c = parse_f64(
                        t.next().ok_or(err(F, ln, ParseErrorKind::BadNumber))?,
                        F,
                        ln,
                    )?;
                }
                if corners.len() / 3 >= limits.max_faces {
                    return Err(Error::LimitExceeded {
                        what: "faces",
                        limit: limits.max_faces,
                        requested: corners.len() / 3 + 1,
                    });
                }
                corners.push(p);
            }
        }
        if !corners.len().is_multiple_of(3) {
            return Err(err(
                F,
                0,
                ParseErrorKind::Invalid("a facet does not have 3 vertices"),
            ));
        }
    }
    // Weld by exact coordinates.
    let mut order: Vec<u32> = (0..corners.len() as u32).collect();
    let key = |p: &[f64; 3]| p.map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
    order.sort_unstable_by(|&a, &b| {
        key(&corners[a as usize])
            .cmp(&key(&corners[b as usize]))
            .then(a.cmp(&b))
    });
    let mut rep = alloc::vec![0u32; corners.len()];
    let mut k = 0;
    while k < order.len() {
        let first = order[k];
        let mut j = k;
        while j < order.len() && key(&corners[order[j] as usize]) == key(&corners[first as usize]) {
            rep[order[j] as usize] = first;
            j += 1;
        }
        k = j;
    }
    let mut b = MeshBuilder::new(limits);
    let mut new_index = alloc::vec![u32::MAX; corners.len()];
    for (c, p) in corners.iter().enumerate() {
        if rep[c] as usize == c {
            new_index[c] = b.vertices.len() as u32;
            b.push_vertex(*p)?;
        }
    }
    for (t, tri) in corners.chunks_exact(3).enumerate() {
        let _ = tri;
        let idx = [0, 1, 2].map(|c| new_index[rep[3 * t + c] as usize] as i64);
        b.push_polygon(&idx, t)?;
    }
    b.finish(None)
}
