//! OFF (Object File Format) reader and writer.
//!
//! Layout: an optional header keyword (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, …), then
//! `nv nf ne` (possibly on the keyword's line; `ne` is ignored), then one vertex per line
//! (`x y z` followed by anything, e.g. colours) and one face per line (`k i1 … ik`
//! followed by anything). `#` starts a comment; CRLF line endings are accepted.

use super::lex::{err, parse_count, parse_f64, parse_i64, tokens, Lines};
use super::{MeshBuilder, ReadLimits, ReadMesh};
use crate::error::{Format, ParseErrorKind, Result};
use crate::mesh::TriMesh;
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Write;

const F: Format = Format::Off;

/// Reads an OFF file.
pub fn read_off(bytes: &[u8], limits: &ReadLimits) -> Result<ReadMesh> {
    let mut lines = Lines::new(bytes);
    let (ln, first) = lines
        .next()
        .ok_or(err(F, 1, ParseErrorKind::UnexpectedEof))?;
    let mut toks: Vec<&[u8]> = tokens(first).collect();
    if toks.first().is_some_and(|t| t.ends_with(b"OFF")) {
        if toks[0].len() > 6 {
            return Err(err(F, ln, ParseErrorKind::BadHeader));
        }
        if toks[0] != b"OFF" && toks[0] != b"COFF" && toks[0] != b"NOFF" && toks[0] != b"CNOFF" {
            // ST/4/n variants carry texture or higher-dimensional data we cannot interpret.
            if toks[0].starts_with(b"4") || toks[0].starts_with(b"n") {
                return Err(err(F, ln, ParseErrorKind::Unsupported("4OFF/nOFF")));
            }
        }
        toks.remove(0);
        if toks.is_empty() {
            let (_, l) = lines
                .next()
                .ok_or(err(F, ln, ParseErrorKind::UnexpectedEof))?;
            toks = tokens(l).collect();
        }
    }
    let ln = lines.line();
    if toks.len() < 2 {
        return Err(err(F, ln, ParseErrorKind::BadHeader));
    }
    let nv = parse_count(toks[0], F, ln)?;
    let nf = parse_count(toks[1], F, ln)?;
    let mut b = MeshBuilder::new(limits);
    // A vertex line has at least 6 bytes ("0 0 0\n"), a face line at least 8.
    let rem = lines.remaining();
    if nv.saturating_mul(6) > rem.saturating_add(6) {
        return Err(err(
            F,
            ln,
            ParseErrorKind::Invalid("header announces more vertices than the file holds"),
        ));
    }
    b.reserve(nv, nf, rem, 6, 8)?;
    for _ in 0..nv {
        let (ln, l) =
            lines
                .next()
                .ok_or(err(F, lines.line() + 1, ParseErrorKind::UnexpectedEof))?;
        let mut t = tokens(l);
        let mut p = [0.0; 3];
        for c in &mut p {
            *c = parse_f64(
                t.next().ok_or(err(F, ln, ParseErrorKind::BadNumber))?,
                F,
                ln,
            )?;
        }
        b.push_vertex(p)?;
    }
    let mut idx: Vec<i64> = Vec::new();
    for fi in 0..nf {
        let (ln, l) =
            lines
                .next()
                .ok_or(err(F, lines.line() + 1, ParseErrorKind::UnexpectedEof))?;
        let mut t = tokens(l);
        let k = parse_i64(
            t.next().ok_or(err(F, ln, ParseErrorKind::BadNumber))?,
            F,
            ln,
        )?;
        if k < 3 {
            return Err(err(F, ln, ParseErrorKind::FaceTooSmall));
        }
        if k as u64 > limits.max_polygon as u64 {
            return Err(crate::Error::LimitExceeded {
                what: "polygon corners",
                limit: limits.max_polygon,
                requested: k as usize,
            });
        }
        idx.clear();
        for _ in 0..k {
            let tok = t.next().ok_or(err(F, ln, ParseErrorKind::UnexpectedEof))?;
            idx.push(parse_i64(tok, F, ln)?);
        }
        b.push_polygon(&idx, fi)?;
    }
    b.finish(None)
}

/// Writes a mesh as ASCII OFF (`OFF`, counts with edge count 0, vertices, triangles).
pub fn write_off(mesh: &TriMesh) -> Vec<u8> {
    let mut s = String::new();
    let _ = writeln!(s, "OFF\n{} {} 0", mesh.n_vertices(), mesh.n_faces());
    for p in mesh.vertices() {
        let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
    }
    for f in mesh.faces() {
        let _ = writeln!(s, "3 {} {} {}", f[0], f[1], f[2]);
    }
    s.into_bytes()
}
