//! Stanford PLY reader (ASCII, binary little and big endian) and binary writer.
//!
//! The header declares elements, each with a count and a list of properties; data follows
//! element by element in header order. The reader takes `x`, `y`, `z` (and optional
//! `red`, `green`, `blue`) from the `vertex` element, in any property order and of any
//! numeric type, and the list property `vertex_indices` (or `vertex_index`) of the `face`
//! element; every other element and property is skipped according to its declared type.

use super::lex::{parse_count, tokens};
use super::{MeshBuilder, ReadLimits, ReadMesh};
use crate::error::{Error, Format, ParseErrorKind, Result};
use crate::mesh::TriMesh;
use alloc::vec::Vec;

const F: Format = Format::Ply;

#[derive(Copy, Clone, Debug, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(t: &[u8]) -> Option<Ty> {
        Some(match t {
            b"char" | b"int8" => Ty::I8,
            b"uchar" | b"uint8" => Ty::U8,
            b"short" | b"int16" => Ty::I16,
            b"ushort" | b"uint16" => Ty::U16,
            b"int" | b"int32" => Ty::I32,
            b"uint" | b"uint32" => Ty::U32,
            b"float" | b"float32" => Ty::F32,
            b"double" | b"float64" => Ty::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
    fn is_float(self) -> bool {
        matches!(self, Ty::F32 | Ty::F64)
    }
}

#[derive(Clone, Debug)]
enum Prop<'a> {
    Scalar(&'a [u8], Ty),
    List(&'a [u8], Ty, Ty),
}

#[derive(Clone, Debug)]
struct Element<'a> {
    name: &'a [u8],
    count: usize,
    props: Vec<Prop<'a>>,
}

#[derive(Copy, Clone, PartialEq)]
enum Encoding {
    Ascii,
    Le,
    Be,
}

fn herr(line: usize, kind: ParseErrorKind) -> Error {
    Error::Parse {
        format: F,
        line,
        binary: false,
        kind,
    }
}

/// Where each needed value lives inside the vertex element.
struct VertexLayout {
    xyz: [usize; 3],
    rgb: Option<[usize; 3]>,
}

/// Reads a PLY file.
pub fn read_ply(bytes: &[u8], limits: &ReadLimits) -> Result<ReadMesh> {
    // --- header ---
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut ended = false;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&c| c == b'\n')
            .map(|e| pos + e)
            .unwrap_or(bytes.len());
        let mut line = &bytes[pos..end];
        if line.last() == Some(&b'\r') {
            line = &line[..line.len() - 1];
        }
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let t: Vec<&[u8]> = tokens(line).collect();
        if line_no == 1 {
            if t.first() != Some(&&b"ply"[..]) {
                return Err(herr(1, ParseErrorKind::BadHeader));
            }
            continue;
        }
        match t.first().copied() {
            None => {}
            Some(b"comment") | Some(b"obj_info") => {}
            Some(b"format") => {
                encoding = Some(match t.get(1).copied() {
                    Some(b"ascii") => Encoding::Ascii,
                    Some(b"binary_little_endian") => Encoding::Le,
                    Some(b"binary_big_endian") => Encoding::Be,
                    _ => return Err(herr(line_no, ParseErrorKind::Unsupported("PLY format"))),
                });
            }
            Some(b"element") => {
                if t.len() < 3 {
                    return Err(herr(line_no, ParseErrorKind::BadHeader));
                }
                elements.push(Element {
                    name: t[1],
                    count: parse_count(t[2], F, line_no)?,
                    props: Vec::new(),
                });
            }
            Some(b"property") => {
                let el = elements
                    .last_mut()
                    .ok_or(herr(line_no, ParseErrorKind::BadHeader))?;
                let bad = herr(line_no, ParseErrorKind::BadHeader);
                if t.get(1) == Some(&&b"list"[..]) {
                    if t.len() < 5 {
                        return Err(bad);
                    }
                    let (ct, it) = (Ty::parse(t[2]).ok_or(bad)?, Ty::parse(t[3]).ok_or(bad)?);
                    if ct.is_float() {
                        return Err(bad);
                    }
                    el.props.push(Prop::List(t[4], ct, it));
                } else {
                    if t.len() < 3 {
                        return Err(bad);
                    }
                    el.props
                        .push(Prop::Scalar(t[2], Ty::parse(t[1]).ok_or(bad)?));
                }
            }
            Some(b"end_header") => {
                ended = true;
                break;
            }
            Some(_) => return Err(herr(line_no, ParseErrorKind::BadHeader)),
        }
    }
    if !ended {
        return Err(herr(line_no, ParseErrorKind::UnexpectedEof));
    }
    let encoding = encoding.ok_or(herr(line_no, ParseErrorKind::BadHeader))?;
    let data = &bytes[pos..];

    let vi = elements
        .iter()
        .position(|e| e.name == b"vertex")
        .ok_or(herr(line_no, ParseErrorKind::Invalid("no vertex element")))?;
    let layout = {
        let find = |name: &[u8]| {
            elements[vi]
                .props
                .iter()
                .position(|p| matches!(p, Prop::Scalar(n, _) if *n == name))
        };
        let xyz = [find(b"x"), find(b"y"), find(b"z")];
        if xyz.iter().any(|p| p.is_none()) {
            return Err(herr(
                line_no,
                ParseErrorKind::Invalid("vertex element lacks x, y or z"),
            ));
        }
        let rgb = match (find(b"red"), find(b"green"), find(b"blue")) {
            (Some(r), Some(g), Some(b)) => Some([r, g, b]),
            _ => None,
        };
        VertexLayout {
            xyz: xyz.map(|p| p.unwrap_or(0)),
            rgb,
        }
    };
    let face_el = elements.iter().position(|e| e.name == b"face");
    let face_prop = match face_el {
        Some(fe) => Some(
            elements[fe]
                .props
                .iter()
                .position(|p| {
                    matches!(p, Prop::List(n, _, _) if *n == b"vertex_indices" || *n == b"vertex_index")
                })
                .ok_or(herr(line_no, ParseErrorKind::Invalid("face element lacks vertex_indices")))?,
        ),
        None => None,
    };
    let nv = elements[vi].count;
    let nf = face_el.map(|f| elements[f].count).unwrap_or(0);
    let mut b = MeshBuilder::new(limits);
    b.check_counts(nv, nf)?;
    // Refuse counts the data cannot hold.
    for e in &elements {
        let min = match encoding {
            Encoding::Ascii => 2,
            _ => e
                .props
                .iter()
                .map(|p| match p {
                    Prop::Scalar(_, t) => t.size(),
                    Prop::List(_, c, _) => c.size(),
                })
                .sum::<usize>()
                .max(1),
        };
        if e.count.saturating_mul(min) > data.len() {
            return Err(herr(
                line_no,
                ParseErrorKind::Invalid("an element count exceeds what the data can hold"),
            ));
        }
    }
    b.reserve(nv, nf, data.len(), 2, 2)?;
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut reader = Reader {
        data,
        pos: 0,
        line: line_no + 1,
        encoding,
        base: pos,
    };
    let mut vals: Vec<f64> = Vec::new();
    let mut idx: Vec<i64> = Vec::new();
    for (ei, e) in elements.iter().enumerate() {
        for item in 0..e.count {
            if ei == vi {
                vals.clear();
                for p in &e.props {
                    match p {
                        Prop::Scalar(_, t) => vals.push(reader.value(*t)?),
                        Prop::List(_, c, t) => {
                            let n = reader.count(*c)?;
                            for _ in 0..n {
                                reader.value(*t)?;
                            }
                            vals.push(0.0);
                        }
                    }
                }
                b.push_vertex(layout.xyz.map(|k| vals[k]))?;
                if let Some(rgb) = layout.rgb {
                    let c = rgb.map(|k| {
                        let t = match &e.props[k] {
                            Prop::Scalar(_, t) => *t,
                            Prop::List(..) => Ty::U8,
                        };
                        let x = vals[k];
                        if t.is_float() {
                            (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
                        } else {
                            x.clamp(0.0, 255.0) as u8
                        }
                    });
                    colors.push(c);
                }
            } else {
                for (pi, p) in e.props.iter().enumerate() {
                    match p {
                        Prop::Scalar(_, t) => {
                            reader.value(*t)?;
                        }
                        Prop::List(_, c, t) => {
                            let n = reader.count(*c)?;
                            let wanted = Some(ei) == face_el && Some(pi) == face_prop;
                            if wanted {
                                if n < 3 {
                                    return Err(reader.err(ParseErrorKind::FaceTooSmall));
                                }
                                if n > limits.max_polygon {
                                    return Err(Error::LimitExceeded {
                                        what: "polygon corners",
                                        limit: limits.max_polygon,
                                        requested: n,
                                    });
                                }
                                idx.clear();
                            }
                            for _ in 0..n {
                                let v = reader.value(*t)?;
                                if wanted {
                                    if libm::trunc(v) != v {
                                        return Err(reader.err(ParseErrorKind::BadNumber));
                                    }
                                    idx.push(v as i64);
                                }
                            }
                            if wanted {
                                b.push_polygon(&idx, item)?;
                            }
                        }
                    }
                }
            }
        }
    }
    let colors = (layout.rgb.is_some() && !colors.is_empty()).then_some(colors);
    b.finish(colors)
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
    encoding: Encoding,
    base: usize,
}

impl Reader<'_> {
    fn err(&self, kind: ParseErrorKind) -> Error {
        match self.encoding {
            Encoding::Ascii => herr(self.line, kind),
            _ => Error::Parse {
                format: F,
                line: self.base + self.pos,
                binary: true,
                kind,
            },
        }
    }

    fn token(&mut self) -> Result<&[u8]> {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            if self.data[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.err(ParseErrorKind::UnexpectedEof));
        }
        Ok(&self.data[start..self.pos])
    }

    fn value(&mut self, t: Ty) -> Result<f64> {
        if self.encoding == Encoding::Ascii {
            let tok = self.token()?;
            let parsed = core::str::from_utf8(tok)
                .ok()
                .and_then(|s| s.parse::<f64>().ok());
            return parsed.ok_or_else(|| self.err(ParseErrorKind::BadNumber));
        }
        let n = t.size();
        if self.pos + n > self.data.len() {
            return Err(self.err(ParseErrorKind::UnexpectedEof));
        }
        let mut buf = [0u8; 8];
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        if self.encoding == Encoding::Be {
            buf[..n].reverse();
        }
        self.pos += n;
        Ok(match t {
            Ty::I8 => buf[0] as i8 as f64,
            Ty::U8 => buf[0] as f64,
            Ty::I16 => i16::from_le_bytes([buf[0], buf[1]]) as f64,
            Ty::U16 => u16::from_le_bytes([buf[0], buf[1]]) as f64,
            Ty::I32 => i32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]) as f64,
            Ty::U32 => u32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]) as f64,
            Ty::F32 => f32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]) as f64,
            Ty::F64 => f64::from_le_bytes(buf),
        })
    }

    fn count(&mut self, t: Ty) -> Result<usize> {
        let v = self.value(t)?;
        if !(v >= 0.0 && libm::trunc(v) == v && v < 1e9) {
            return Err(self.err(ParseErrorKind::Invalid("bad list length")));
        }
        Ok(v as usize)
    }
}

/// Writes a mesh as binary little-endian PLY with `double x, y, z`, optional
/// `uchar red, green, blue`, and `list uchar int vertex_indices`.
pub fn write_ply(mesh: &TriMesh, colors: Option<&[[u8; 3]]>) -> Result<Vec<u8>> {
    if let Some(c) = colors {
        if c.len() != mesh.n_vertices() {
            return Err(Error::ShapeMismatch {
                what: "vertex colours",
                expected: mesh.n_vertices(),
                got: c.len(),
            });
        }
    }
    use core::fmt::Write;
    let mut h = alloc::string::String::new();
    let _ = write!(
        h,
        "ply\nformat binary_little_endian 1.0\ncomment written by duofm\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        mesh.n_vertices()
    );
    if colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    let _ = write!(
        h,
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.n_faces()
    );
    let mut out = h.into_bytes();
    out.reserve(mesh.n_vertices() * 27 + mesh.n_faces() * 13);
    for (i, p) in mesh.vertices().iter().enumerate() {
        for c in p {
            out.extend_from_slice(&c.to_le_bytes());
        }
        if let Some(c) = colors {
            out.extend_from_slice(&c[i]);
        }
    }
    for f in mesh.faces() {
        out.push(3);
        for &i in f {
            out.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    Ok(out)
}
