//! The text of a logger export as the reader sees it: UTF-8 with or
//! without a byte-order mark, or Latin-1 (Windows exports write `°` as the
//! single byte 0xB0). Every byte sequence decodes; which encoding was taken
//! is reported.

/// The encoding a file was read in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-8 (a byte-order mark, if any, removed).
    Utf8,
    /// Latin-1 (ISO 8859-1): the file was not valid UTF-8.
    Latin1,
}

/// The text of `bytes`: UTF-8 when it is valid UTF-8 (without its BOM),
/// else Latin-1, byte for character. Valid UTF-8 keeps its buffer (a race's
/// telemetry is tens of MB).
pub fn decode(mut bytes: Vec<u8>) -> (String, Encoding) {
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        bytes.drain(..3);
    }
    match String::from_utf8(bytes) {
        Ok(t) => (t, Encoding::Utf8),
        Err(e) => (
            e.into_bytes().iter().map(|&b| b as char).collect(),
            Encoding::Latin1,
        ),
    }
}

/// The text of borrowed `bytes`, as [`decode`]: valid UTF-8 is borrowed
/// (no copy of a race's tens of MB), anything else decoded into a new
/// string.
pub fn decode_borrowed(bytes: &[u8]) -> (std::borrow::Cow<'_, str>, Encoding) {
    let body = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    match std::str::from_utf8(body) {
        Ok(t) => (std::borrow::Cow::Borrowed(t), Encoding::Utf8),
        Err(_) => (
            std::borrow::Cow::Owned(body.iter().map(|&b| b as char).collect()),
            Encoding::Latin1,
        ),
    }
}
