//! The safetensors container (Hugging Face): an 8-byte little-endian header length `N`, a
//! UTF-8 JSON header of `N` bytes mapping each tensor name to
//! `{"dtype", "shape", "data_offsets": [begin, end]}` (offsets into the byte buffer that
//! follows) plus an optional `"__metadata__"` object of strings, then the raw row-major
//! little-endian data. PyTorch's `safetensors.torch.save_file` writes exactly this, so
//! DiffusionNet weights move between duofm and PyTorch without conversion.
//!
//! The reader is written for untrusted input: the header length, every offset and every
//! shape is checked against the input (with overflow checks) before anything is sliced,
//! JSON nesting is bounded, and nothing is allocated from a declared count.

use alloc::string::String;
use alloc::vec::Vec;

use crate::error::{Error, Format, ParseErrorKind, Result};

/// Element types (the subset with a fixed little-endian encoding that duofm handles).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `F32`.
    F32,
    /// `F64`.
    F64,
    /// `I32`.
    I32,
    /// `I64`.
    I64,
    /// `U8`.
    U8,
}

impl Dtype {
    fn parse(s: &str) -> Option<Dtype> {
        Some(match s {
            "F32" => Dtype::F32,
            "F64" => Dtype::F64,
            "I32" => Dtype::I32,
            "I64" => Dtype::I64,
            "U8" => Dtype::U8,
            _ => return None,
        })
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 | Dtype::I32 => 4,
            Dtype::F64 | Dtype::I64 => 8,
            Dtype::U8 => 1,
        }
    }
}

/// One tensor, borrowing its bytes from the input.
#[derive(Clone, Debug, PartialEq)]
pub struct TensorView<'a> {
    /// Name (the PyTorch `state_dict` key).
    pub name: String,
    /// Element type.
    pub dtype: Dtype,
    /// Shape.
    pub shape: Vec<usize>,
    /// Raw little-endian data (`Π shape · dtype size` bytes).
    pub data: &'a [u8],
}

impl TensorView<'_> {
    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.data.len() / self.dtype.size()
    }

    /// The values as `f32` (from `F32` or `F64`); other types are an error.
    pub fn to_f32(&self) -> Result<Vec<f32>> {
        match self.dtype {
            Dtype::F32 => Ok(self
                .data
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()),
            Dtype::F64 => Ok(self
                .data
                .chunks_exact(8)
                .map(|c| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(c);
                    f64::from_le_bytes(b) as f32
                })
                .collect()),
            _ => Err(bad(
                0,
                ParseErrorKind::Unsupported("tensor is not floating point"),
            )),
        }
    }
}

/// A parsed file: tensors in file order and the metadata strings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SafeTensors<'a> {
    /// The tensors.
    pub tensors: Vec<TensorView<'a>>,
    /// `__metadata__` key/value pairs.
    pub metadata: Vec<(String, String)>,
}

impl<'a> SafeTensors<'a> {
    /// The tensor called `name`.
    pub fn get(&self, name: &str) -> Option<&TensorView<'a>> {
        self.tensors.iter().find(|t| t.name == name)
    }
}

fn bad(at: usize, kind: ParseErrorKind) -> Error {
    Error::Parse {
        format: Format::Safetensors,
        line: at,
        binary: true,
        kind,
    }
}

/// Largest header accepted (100 MB, the limit of the reference implementation).
const MAX_HEADER: usize = 100_000_000;
/// Deepest JSON nesting accepted.
const MAX_DEPTH: usize = 8;

/// A minimal JSON value: what a safetensors header can hold.
#[derive(Debug)]
enum Json {
    Str(String),
    Num(u64),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
    Other,
}

struct Parser<'b> {
    s: &'b [u8],
    pos: usize,
    base: usize,
}

impl Parser<'_> {
    fn err(&self, what: &'static str) -> Error {
        bad(self.base + self.pos, ParseErrorKind::Invalid(what))
    }

    fn ws(&mut self) {
        while self.pos < self.s.len() && matches!(self.s[self.pos], b' ' | b'\t' | b'\n' | b'\r') {
            self.pos += 1;
        }
    }

    fn eat(&mut self, c: u8) -> Result<()> {
        self.ws();
        if self.s.get(self.pos) == Some(&c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err("unexpected character in JSON header"))
        }
    }

    fn string(&mut self) -> Result<String> {
        self.eat(b'"')?;
        let mut out: Vec<u8> = Vec::new();
        loop {
            let c = *self
                .s
                .get(self.pos)
                .ok_or(self.err("unterminated string"))?;
            self.pos += 1;
            match c {
                b'"' => break,
                b'\\' => {
                    let e = *self
                        .s
                        .get(self.pos)
                        .ok_or(self.err("unterminated string"))?;
                    self.pos += 1;
                    let ch = match e {
                        b'"' => '"',
                        b'\\' => '\\',
                        b'/' => '/',
                        b'b' => '\u{8}',
                        b'f' => '\u{c}',
                        b'n' => '\n',
                        b'r' => '\r',
                        b't' => '\t',
                        b'u' => {
                            let h = self
                                .s
                                .get(self.pos..self.pos + 4)
                                .ok_or(self.err("bad \\u escape"))?;
                            self.pos += 4;
                            let h =
                                core::str::from_utf8(h).map_err(|_| self.err("bad \\u escape"))?;
                            let v = u32::from_str_radix(h, 16)
                                .map_err(|_| self.err("bad \\u escape"))?;
                            char::from_u32(v).unwrap_or('\u{fffd}')
                        }
                        _ => return Err(self.err("bad escape")),
                    };
                    let mut buf = [0u8; 4];
                    out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
                }
                c if c < 0x20 => return Err(self.err("control character in string")),
                c => out.push(c),
            }
        }
        String::from_utf8(out).map_err(|_| self.err("string is not UTF-8"))
    }

    fn value(&mut self, depth: usize) -> Result<Json> {
        if depth > MAX_DEPTH {
            return Err(self.err("JSON nested too deeply"));
        }
        self.ws();
        match self.s.get(self.pos) {
            Some(b'"') => Ok(Json::Str(self.string()?)),
            Some(b'{') => {
                self.pos += 1;
                let mut v = Vec::new();
                self.ws();
                if self.s.get(self.pos) == Some(&b'}') {
                    self.pos += 1;
                    return Ok(Json::Obj(v));
                }
                loop {
                    let k = self.string()?;
                    self.eat(b':')?;
                    let x = self.value(depth + 1)?;
                    v.push((k, x));
                    self.ws();
                    match self.s.get(self.pos) {
                        Some(b',') => self.pos += 1,
                        Some(b'}') => {
                            self.pos += 1;
                            return Ok(Json::Obj(v));
                        }
                        _ => return Err(self.err("expected ',' or '}'")),
                    }
                }
            }
            Some(b'[') => {
                self.pos += 1;
                let mut v = Vec::new();
                self.ws();
                if self.s.get(self.pos) == Some(&b']') {
                    self.pos += 1;
                    return Ok(Json::Arr(v));
                }
                loop {
                    v.push(self.value(depth + 1)?);
                    self.ws();
                    match self.s.get(self.pos) {
                        Some(b',') => self.pos += 1,
                        Some(b']') => {
                            self.pos += 1;
                            return Ok(Json::Arr(v));
                        }
                        _ => return Err(self.err("expected ',' or ']'")),
                    }
                }
            }
            Some(c) if c.is_ascii_digit() => {
                let mut v: u64 = 0;
                while let Some(&d) = self.s.get(self.pos) {
                    if !d.is_ascii_digit() {
                        break;
                    }
                    v = v
                        .checked_mul(10)
                        .and_then(|v| v.checked_add((d - b'0') as u64))
                        .ok_or(self.err("integer overflows"))?;
                    self.pos += 1;
                }
                if matches!(self.s.get(self.pos), Some(b'.' | b'e' | b'E')) {
                    return Err(self.err("expected an integer"));
                }
                Ok(Json::Num(v))
            }
            Some(_) => {
                for lit in [&b"true"[..], b"false", b"null"] {
                    if self.s[self.pos..].starts_with(lit) {
                        self.pos += lit.len();
                        return Ok(Json::Other);
                    }
                }
                Err(self.err("unexpected character in JSON header"))
            }
            None => Err(self.err("unexpected end of JSON header")),
        }
    }
}

fn to_usize(j: &Json, p: &Parser<'_>) -> Result<usize> {
    match j {
        Json::Num(v) => usize::try_from(*v).map_err(|_| p.err("integer too large")),
        _ => Err(p.err("expected an integer")),
    }
}

/// Parses a safetensors file.
pub fn read_safetensors(bytes: &[u8]) -> Result<SafeTensors<'_>> {
    if bytes.len() < 8 {
        return Err(bad(0, ParseErrorKind::UnexpectedEof));
    }
    let mut l = [0u8; 8];
    l.copy_from_slice(&bytes[..8]);
    let hlen = u64::from_le_bytes(l);
    if hlen > MAX_HEADER as u64 || hlen > (bytes.len() - 8) as u64 {
        return Err(bad(0, ParseErrorKind::BadHeader));
    }
    let hlen = hlen as usize;
    let header = &bytes[8..8 + hlen];
    let buf = &bytes[8 + hlen..];
    let mut p = Parser {
        s: header,
        pos: 0,
        base: 8,
    };
    let root = p.value(0)?;
    p.ws();
    if p.pos != header.len() {
        return Err(p.err("trailing bytes after the JSON header"));
    }
    let Json::Obj(entries) = root else {
        return Err(p.err("header is not a JSON object"));
    };
    let mut out = SafeTensors::default();
    for (name, v) in entries {
        if name == "__metadata__" {
            let Json::Obj(m) = v else {
                return Err(p.err("__metadata__ is not an object"));
            };
            for (k, x) in m {
                match x {
                    Json::Str(s) => out.metadata.push((k, s)),
                    _ => return Err(p.err("__metadata__ values must be strings")),
                }
            }
            continue;
        }
        let Json::Obj(fields) = v else {
            return Err(p.err("tensor entry is not an object"));
        };
        let (mut dtype, mut shape, mut offs) = (None, None, None);
        for (k, x) in &fields {
            match k.as_str() {
                "dtype" => match x {
                    Json::Str(s) => {
                        dtype = Some(Dtype::parse(s).ok_or(bad(
                            8,
                            ParseErrorKind::Unsupported(
                                "tensor dtype (only F32, F64, I32, I64, U8)",
                            ),
                        ))?)
                    }
                    _ => return Err(p.err("dtype is not a string")),
                },
                "shape" => match x {
                    Json::Arr(a) => {
                        shape = Some(
                            a.iter()
                                .map(|d| to_usize(d, &p))
                                .collect::<Result<Vec<_>>>()?,
                        )
                    }
                    _ => return Err(p.err("shape is not an array")),
                },
                "data_offsets" => match x {
                    Json::Arr(a) if a.len() == 2 => {
                        offs = Some((to_usize(&a[0], &p)?, to_usize(&a[1], &p)?))
                    }
                    _ => return Err(p.err("data_offsets is not a pair")),
                },
                _ => {}
            }
        }
        let (Some(dtype), Some(shape), Some((b, e))) = (dtype, shape, offs) else {
            return Err(p.err("tensor entry lacks dtype, shape or data_offsets"));
        };
        let numel = shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .and_then(|n| n.checked_mul(dtype.size()))
            .ok_or(p.err("tensor size overflows"))?;
        if b > e || e > buf.len() || e - b != numel {
            return Err(p.err("data_offsets disagree with the shape or the file size"));
        }
        out.tensors.push(TensorView {
            name,
            dtype,
            shape,
            data: &buf[b..e],
        });
    }
    Ok(out)
}

fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = core::fmt::Write::write_fmt(out, format_args!("\\u{:04x}", c as u32));
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Writes `f32` tensors (name, shape, row-major data) and metadata as a safetensors file.
/// Tensors are written in the order given; the header is padded to a multiple of 8 bytes.
pub fn write_safetensors(
    tensors: &[(&str, &[usize], &[f32])],
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>> {
    let mut h = String::from("{");
    if !metadata.is_empty() {
        h.push_str("\"__metadata__\":{");
        for (i, (k, v)) in metadata.iter().enumerate() {
            if i > 0 {
                h.push(',');
            }
            json_string(&mut h, k);
            h.push(':');
            json_string(&mut h, v);
        }
        h.push('}');
    }
    let mut off = 0usize;
    for (i, (name, shape, data)) in tensors.iter().enumerate() {
        if *name == "__metadata__" {
            return Err(Error::InvalidParameter {
                what: "tensor name __metadata__ is reserved",
            });
        }
        let numel: usize = shape.iter().product();
        if numel != data.len() {
            return Err(Error::ShapeMismatch {
                what: "tensor data vs shape",
                expected: numel,
                got: data.len(),
            });
        }
        if i > 0 || !metadata.is_empty() {
            h.push(',');
        }
        json_string(&mut h, name);
        h.push_str(":{\"dtype\":\"F32\",\"shape\":[");
        for (j, d) in shape.iter().enumerate() {
            if j > 0 {
                h.push(',');
            }
            let _ = core::fmt::Write::write_fmt(&mut h, format_args!("{d}"));
        }
        let end = off + 4 * numel;
        let _ =
            core::fmt::Write::write_fmt(&mut h, format_args!("],\"data_offsets\":[{off},{end}]}}"));
        off = end;
    }
    h.push('}');
    while (h.len() + 8) % 8 != 0 {
        h.push(' ');
    }
    let mut out = Vec::with_capacity(8 + h.len() + off);
    out.extend_from_slice(&(h.len() as u64).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    for (_, _, data) in tensors {
        for v in data.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    #[test]
    fn round_trip() {
        let a = [1.0f32, -2.5, 3.0, 4.0, 5.0, 6.0];
        let b = [7.0f32];
        let bytes = write_safetensors(
            &[("w.weight", &[2, 3], &a), ("t\"q", &[1], &b)],
            &[("format", "pt")],
        )
        .unwrap();
        let st = read_safetensors(&bytes).unwrap();
        assert_eq!(st.metadata, vec![("format".into(), "pt".into())]);
        let w = st.get("w.weight").unwrap();
        assert_eq!(w.shape, vec![2, 3]);
        assert_eq!(w.to_f32().unwrap(), a.to_vec());
        assert_eq!(st.get("t\"q").unwrap().to_f32().unwrap(), vec![7.0]);
    }

    #[test]
    fn hostile_headers_are_errors() {
        let ok = write_safetensors(&[("x", &[2], &[1.0, 2.0])], &[]).unwrap();
        // Truncations never panic.
        for cut in 0..ok.len() {
            let _ = read_safetensors(&ok[..cut]);
        }
        let mk = |h: &str| {
            let mut v = (h.len() as u64).to_le_bytes().to_vec();
            v.extend_from_slice(h.as_bytes());
            v.extend_from_slice(&[0u8; 16]);
            v
        };
        for h in [
            r#"{"x":{"dtype":"F32","shape":[4],"data_offsets":[0,8]}}"#,
            r#"{"x":{"dtype":"F32","shape":[99999999999],"data_offsets":[0,16]}}"#,
            r#"{"x":{"dtype":"F32","shape":[18446744073709551615,2],"data_offsets":[0,16]}}"#,
            r#"{"x":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}}"#,
            r#"{"x":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}}"#,
            r#"{"x":{"dtype":"F32","shape":[2]}}"#,
            r#"[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]"#,
            r#"{"x":1.5}"#,
            r#"{"x""#,
        ] {
            assert!(read_safetensors(&mk(h)).is_err(), "{h}");
        }
        let mut huge = u64::MAX.to_le_bytes().to_vec();
        huge.extend_from_slice(b"{}");
        assert!(read_safetensors(&huge).is_err());
        assert!(read_safetensors(&mk(
            r#"{"x":{"dtype":"F32","shape":[],"data_offsets":[0,4]}}"#
        ))
        .is_ok());
    }
}
