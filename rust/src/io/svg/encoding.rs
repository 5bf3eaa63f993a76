//! The text encoding of an SVG file (see the `# Encoding` notes of [`super`]).

use crate::{Error, Result};

/// The text of an SVG file: UTF-8 (with or without a byte-order mark), UTF-16 (with a
/// byte-order mark, or without one when the file starts with `<?`), or ISO-8859-1 /
/// windows-1252 / US-ASCII when the XML declaration says so (`<?xml version="1.0"
/// encoding="ISO-8859-1"?>`). Anything else that is not UTF-8 is an input error.
pub fn decode_svg(bytes: Vec<u8>, file: &str) -> Result<String> {
    let utf16 = |body: &[u8], big_endian: bool| -> Result<String> {
        if body.len() % 2 != 0 {
            return Err(Error::input_in(
                file,
                "not UTF-16 text (odd number of bytes after the byte-order mark)",
            ));
        }
        let units: Vec<u16> = body
            .chunks_exact(2)
            .map(|c| {
                if big_endian {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                }
            })
            .collect();
        String::from_utf16(&units)
            .map_err(|_| Error::input_in(file, "not UTF-16 text (an unpaired surrogate)"))
    };
    match bytes.as_slice() {
        [0xef, 0xbb, 0xbf, ..] => {}
        [0xff, 0xfe, rest @ ..] => return utf16(rest, false),
        [0xfe, 0xff, rest @ ..] => return utf16(rest, true),
        [b'<', 0, b'?', 0, ..] => return utf16(&bytes, false),
        [0, b'<', 0, b'?', ..] => return utf16(&bytes, true),
        _ => {}
    }
    let declared = declared_encoding(&bytes).map(|e| e.to_ascii_lowercase());
    let single_byte = |table: &dyn Fn(u8) -> char| bytes.iter().map(|&b| table(b)).collect();
    match declared.as_deref() {
        Some("iso-8859-1" | "iso8859-1" | "iso_8859-1" | "latin1" | "latin-1" | "l1") => {
            return Ok(single_byte(&|b| b as char));
        }
        Some("windows-1252" | "cp1252") => return Ok(single_byte(&windows_1252)),
        _ => {}
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let why = match declared.as_deref() {
            None | Some("utf-8" | "utf8") => format!(
                "not UTF-8 text (invalid byte at offset {at}); SVG files must be UTF-8, \
                 UTF-16 or declare their encoding (ISO-8859-1, windows-1252)"
            ),
            Some(enc) => format!(
                "the declared encoding '{}' is not supported and the file is not UTF-8 \
                 (invalid byte at offset {at}); supported: UTF-8, UTF-16, ISO-8859-1, \
                 windows-1252, US-ASCII",
                enc.escape_default()
            ),
        };
        Error::input_in(file, why)
    })
}

/// The `encoding` of an XML declaration at the start of `bytes` (ASCII-compatible
/// encodings only), e.g. `ISO-8859-1` from `<?xml version="1.0" encoding="ISO-8859-1"?>`.
fn declared_encoding(bytes: &[u8]) -> Option<&str> {
    let bytes = bytes.strip_prefix(&[0xef, 0xbb, 0xbf]).unwrap_or(bytes);
    let head = bytes.strip_prefix(b"<?xml")?;
    let end = head.iter().take(256).position(|&b| b == b'>')?;
    let decl = std::str::from_utf8(&head[..end]).ok()?;
    let at = decl.find("encoding")? + "encoding".len();
    let rest = decl[at..].trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let rest = &rest[1..];
    Some(&rest[..rest.find(quote)?])
}

/// windows-1252: ISO-8859-1 except 0x80..0x9F (the five undefined bytes map to U+FFFD).
fn windows_1252(b: u8) -> char {
    const HIGH: [char; 32] = [
        '€', '\u{fffd}', '‚', 'ƒ', '„', '…', '†', '‡', 'ˆ', '‰', 'Š', '‹', 'Œ', '\u{fffd}', 'Ž',
        '\u{fffd}', '\u{fffd}', '‘', '’', '“', '”', '•', '–', '—', '˜', '™', 'š', '›', 'œ',
        '\u{fffd}', 'ž', 'Ÿ',
    ];
    match b {
        0x80..=0x9f => HIGH[(b - 0x80) as usize],
        _ => b as char,
    }
}
