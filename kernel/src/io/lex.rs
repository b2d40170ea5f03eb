//! Small lexing helpers shared by the text readers: lines with numbers, comments stripped,
//! ASCII-whitespace tokens, and number parsing that reports the line.

use crate::error::{Error, Format, ParseErrorKind, Result};

/// Leading ASCII whitespace removed.
pub(crate) fn trim_start(s: &[u8]) -> &[u8] {
    let k = s
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(s.len());
    &s[k..]
}

/// Iterates over `(line_number, content)` with `#` comments and `\r` removed; blank lines
/// are skipped.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    line: usize,
    /// Byte offset of the start of `rest` in the original input.
    pub(crate) offset: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Lines {
            rest: bytes,
            line: 0,
            offset: 0,
        }
    }
    /// Bytes not yet consumed.
    pub(crate) fn remaining(&self) -> usize {
        self.rest.len()
    }
    /// The number of the last line returned.
    pub(crate) fn line(&self) -> usize {
        self.line
    }
    /// The next raw line (comments kept, `\r` trimmed), blank or not.
    pub(crate) fn next_raw(&mut self) -> Option<(usize, &'a [u8])> {
        if self.rest.is_empty() {
            return None;
        }
        let end = self.rest.iter().position(|&c| c == b'\n');
        let (l, rest) = match end {
            Some(e) => (&self.rest[..e], &self.rest[e + 1..]),
            None => (self.rest, &self.rest[self.rest.len()..]),
        };
        self.offset += self.rest.len() - rest.len();
        self.rest = rest;
        self.line += 1;
        let l = match l.last() {
            Some(b'\r') => &l[..l.len() - 1],
            _ => l,
        };
        Some((self.line, l))
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let (n, l) = self.next_raw()?;
            let l = match l.iter().position(|&c| c == b'#') {
                Some(k) => &l[..k],
                None => l,
            };
            if l.iter().any(|&c| !is_sep(c)) {
                return Some((n, l));
            }
        }
    }
}

/// Token separators: ASCII whitespace, vertical tab and NUL.
#[inline]
pub(crate) fn is_sep(c: u8) -> bool {
    c.is_ascii_whitespace() || c == 0 || c == 0x0b
}

/// Separator-delimited tokens of a line (see [`is_sep`]).
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&c| is_sep(c)).filter(|t| !t.is_empty())
}

pub(crate) fn err(format: Format, line: usize, kind: ParseErrorKind) -> Error {
    Error::Parse {
        format,
        line,
        binary: false,
        kind,
    }
}

/// Parses a float token.
pub(crate) fn parse_f64(tok: &[u8], format: Format, line: usize) -> Result<f64> {
    core::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or(err(format, line, ParseErrorKind::BadNumber))
}

/// Parses an integer token.
pub(crate) fn parse_i64(tok: &[u8], format: Format, line: usize) -> Result<i64> {
    core::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<i64>().ok())
        .ok_or(err(format, line, ParseErrorKind::BadNumber))
}

/// Parses a non-negative count token.
pub(crate) fn parse_count(tok: &[u8], format: Format, line: usize) -> Result<usize> {
    core::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .ok_or(err(format, line, ParseErrorKind::BadHeader))
}
