//! Text encodings a take's file may come in besides UTF-8.
//!
//! Windows tools write UTF-16: Excel's "Unicode Text" export (tab-separated, little-endian, with a byte-order
//! mark), Windows PowerShell 5's `>` and `Out-File`, and C# loggers that use `Encoding.Unicode`. Every reader
//! here works on UTF-8 bytes, so such a file is decoded once, before its layout is sniffed; line numbers stay
//! the file's own, since each line decodes to one line. The standard library's `char::decode_utf16` does the
//! decoding; a crate such as `encoding_rs` would add a dependency for this one encoding.

use crate::error::{Error, Location, Result};
use std::borrow::Cow;

/// The encoding a take's bytes were decoded from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Utf8,
    Utf16Le,
    Utf16Be,
}

impl Encoding {
    /// The name `info` shows (the take's `text_encoding` metadata).
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Utf8 => "UTF-8",
            Encoding::Utf16Le => "UTF-16LE",
            Encoding::Utf16Be => "UTF-16BE",
        }
    }

    /// From [`Encoding::name`].
    pub fn from_name(name: &str) -> Option<Encoding> {
        [Encoding::Utf8, Encoding::Utf16Le, Encoding::Utf16Be]
            .into_iter()
            .find(|e| e.name() == name)
    }
}

/// Which UTF-16 the bytes are, if they are: a byte-order mark (`FF FE` little-endian, `FE FF` big-endian), or
/// without one, text whose first 16 code units are all ASCII with the zero byte on one side (a file that was
/// written without a mark; no binary layout read here starts so: a C3D file's second byte is 0x50).
fn utf16_kind(bytes: &[u8]) -> Option<(Encoding, usize)> {
    if bytes.starts_with(&[0xFF, 0xFE]) {
        return Some((Encoding::Utf16Le, 2));
    }
    if bytes.starts_with(&[0xFE, 0xFF]) {
        return Some((Encoding::Utf16Be, 2));
    }
    if bytes.len() < 32 {
        return None;
    }
    let text = |b: u8| b == b'\t' || b == b'\n' || b == b'\r' || (0x20..0x7F).contains(&b);
    let units = bytes[..32].chunks_exact(2);
    if units.clone().all(|u| text(u[0]) && u[1] == 0) {
        Some((Encoding::Utf16Le, 0))
    } else if units.clone().all(|u| u[0] == 0 && text(u[1])) {
        Some((Encoding::Utf16Be, 0))
    } else {
        None
    }
}

/// The bytes as UTF-8 for the readers: UTF-16 text decoded (its byte-order mark dropped), anything else as it
/// is. An odd byte count or a lone surrogate in UTF-16 text is an error naming its line.
pub fn to_utf8(bytes: &[u8]) -> Result<(Cow<'_, [u8]>, Encoding)> {
    let Some((enc, skip)) = utf16_kind(bytes) else {
        return Ok((Cow::Borrowed(bytes), Encoding::Utf8));
    };
    let body = &bytes[skip..];
    let units = body.chunks_exact(2).map(|u| match enc {
        Encoding::Utf16Be => u16::from_be_bytes([u[0], u[1]]),
        _ => u16::from_le_bytes([u[0], u[1]]),
    });
    let mut out = String::with_capacity(body.len() / 2);
    let mut line = 1usize;
    for c in char::decode_utf16(units) {
        match c {
            Ok(c) => {
                line += usize::from(c == '\n');
                out.push(c);
            }
            Err(e) => {
                return Err(Error::format(
                    Location::line(line),
                    format!(
                        "not valid {} text (a lone surrogate 0x{:04X})",
                        enc.name(),
                        e.unpaired_surrogate()
                    ),
                ))
            }
        }
    }
    if body.len() % 2 == 1 {
        return Err(Error::format(
            Location::line(line),
            format!(
                "{} text with an odd number of bytes (the file is cut off)",
                enc.name()
            ),
        ));
    }
    Ok((Cow::Owned(out.into_bytes()), enc))
}

/// `text` encoded back as `enc` (with a byte-order mark, as the Windows tools write and read it), for writers
/// that give a file back in its own layout.
pub fn encode(text: &str, enc: Encoding) -> Vec<u8> {
    match enc {
        Encoding::Utf8 => text.as_bytes().to_vec(),
        Encoding::Utf16Le => [0xFF, 0xFE]
            .into_iter()
            .chain(text.encode_utf16().flat_map(u16::to_le_bytes))
            .collect(),
        Encoding::Utf16Be => [0xFE, 0xFF]
            .into_iter()
            .chain(text.encode_utf16().flat_map(u16::to_be_bytes))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn le(s: &str, bom: bool) -> Vec<u8> {
        let mut v = if bom { vec![0xFF, 0xFE] } else { vec![] };
        v.extend(s.encode_utf16().flat_map(u16::to_le_bytes));
        v
    }

    #[test]
    fn utf8_passes_through_borrowed() {
        let b = b"\xEF\xBB\xBFframe,FootLeftX\n0,1\n";
        let (out, enc) = to_utf8(b).unwrap();
        assert!(matches!(out, Cow::Borrowed(_)));
        assert_eq!((&*out, enc), (&b[..], Encoding::Utf8));
    }

    #[test]
    fn utf16_with_and_without_a_mark_decodes_and_encodes_back() {
        let s = "frame\tFootLeftX\tFootLeftY\r\n0\t0,25\t1\r\n";
        for bom in [true, false] {
            let b = le(s, bom);
            let (out, enc) = to_utf8(&b).unwrap();
            assert_eq!(
                (std::str::from_utf8(&out).unwrap(), enc),
                (s, Encoding::Utf16Le)
            );
        }
        let be: Vec<u8> = [0xFE, 0xFF]
            .into_iter()
            .chain(s.encode_utf16().flat_map(u16::to_be_bytes))
            .collect();
        assert_eq!(to_utf8(&be).unwrap().1, Encoding::Utf16Be);
        assert_eq!(encode(s, Encoding::Utf16Le), le(s, true));
        assert_eq!(encode(s, Encoding::Utf16Be), be);
        assert_eq!(Encoding::from_name("UTF-16BE"), Some(Encoding::Utf16Be));
    }

    #[test]
    fn broken_utf16_names_its_line() {
        let mut b = le("a,b\n1,2\n", true);
        b.extend([0x00, 0xD8, b'3', 0]); // a high surrogate followed by '3'
        let e = to_utf8(&b).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("lone surrogate 0xD800"),
            "{e}"
        );
        let mut b = le("a,b\n", true);
        b.push(b'1');
        let e = to_utf8(&b).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("odd number of bytes"),
            "{e}"
        );
    }

    #[test]
    fn binary_and_short_files_are_not_utf16() {
        // A C3D header: parameter block 2, key 0x50.
        let mut c3d = vec![0x02, 0x50];
        c3d.resize(512, 0);
        assert_eq!(to_utf8(&c3d).unwrap().1, Encoding::Utf8);
        assert_eq!(to_utf8(&le("a,b", false)).unwrap().1, Encoding::Utf8);
    }
}
