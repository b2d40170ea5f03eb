//! Wavefront OBJ reader and writer.
//!
//! Read: `v x y z [w | r g b]` and `f` with `i`, `i/t`, `i//n` or `i/t/n` corners; indices
//! are 1-based, negative indices count back from the last vertex defined so far; polygons
//! are fan-triangulated. Every other statement (`vt`, `vn`, `g`, `o`, `s`, `usemtl`,
//! `mtllib`, `l`, `p`, …) is skipped. Vertex colours given as `v x y z r g b` (values in
//! `[0, 1]`) are kept when every vertex has them.

use super::lex::{err, parse_f64, parse_i64, tokens, Lines};
use super::{MeshBuilder, ReadLimits, ReadMesh};
use crate::error::{Format, ParseErrorKind, Result};
use crate::mesh::TriMesh;
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Write;

const F: Format = Format::Obj;

/// Reads an OBJ file.
pub fn read_obj(bytes: &[u8], limits: &ReadLimits) -> Result<ReadMesh> {
    let mut b = MeshBuilder::new(limits);
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut all_colored = true;
    let mut idx: Vec<i64> = Vec::new();
    let mut face_no = 0usize;
    for (ln, line) in Lines::new(bytes) {
        let mut t = tokens(line);
        let Some(kw) = t.next() else { continue };
        match kw {
            b"v" => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    *c = parse_f64(
                        t.next().ok_or(err(F, ln, ParseErrorKind::BadNumber))?,
                        F,
                        ln,
                    )?;
                }
                let rest: Vec<&[u8]> = t.collect();
                if rest.len() >= 3 && all_colored {
                    let mut c = [0u8; 3];
                    for k in 0..3 {
                        let x = parse_f64(rest[k], F, ln)?;
                        c[k] = (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
                    }
                    colors.push(c);
                } else {
                    all_colored = false;
                }
                b.push_vertex(p)?;
            }
            b"f" => {
                idx.clear();
                let n = b.vertices.len() as i64;
                for corner in t {
                    let vtok = corner.split(|&c| c == b'/').next().unwrap_or(b"");
                    let i = parse_i64(vtok, F, ln)?;
                    let i0 = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        n + i
                    } else {
                        return Err(err(F, ln, ParseErrorKind::Invalid("vertex index 0")));
                    };
                    idx.push(i0);
                    if idx.len() > limits.max_polygon {
                        return Err(crate::Error::LimitExceeded {
                            what: "polygon corners",
                            limit: limits.max_polygon,
                            requested: idx.len(),
                        });
                    }
                }
                if idx.len() < 3 {
                    return Err(err(F, ln, ParseErrorKind::FaceTooSmall));
                }
                b.push_polygon(&idx, face_no)?;
                face_no += 1;
            }
            _ => {}
        }
    }
    if b.vertices.is_empty() && b.faces.is_empty() {
        return Err(err(F, 1, ParseErrorKind::Invalid("no vertices or faces")));
    }
    let colors = (all_colored && !colors.is_empty()).then_some(colors);
    b.finish(colors)
}

/// Writes a mesh as OBJ; with `colors` (one RGB per vertex) each vertex line is
/// `v x y z r g b` with channels in `[0, 1]`.
pub fn write_obj(mesh: &TriMesh, colors: Option<&[[u8; 3]]>) -> crate::Result<Vec<u8>> {
    if let Some(c) = colors {
        if c.len() != mesh.n_vertices() {
            return Err(crate::Error::ShapeMismatch {
                what: "vertex colours",
                expected: mesh.n_vertices(),
                got: c.len(),
            });
        }
    }
    let mut s = String::new();
    for (i, p) in mesh.vertices().iter().enumerate() {
        match colors {
            Some(c) => {
                let [r, g, bl] = c[i].map(|x| x as f64 / 255.0);
                let _ = writeln!(s, "v {} {} {} {r} {g} {bl}", p[0], p[1], p[2]);
            }
            None => {
                let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
            }
        }
    }
    for f in mesh.faces() {
        let _ = writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    Ok(s.into_bytes())
}
