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
/// else Latin-1, byte for character.
pub fn decode(bytes: &[u8]) -> (String, Encoding) {
    let bytes = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(t) => (t.to_string(), Encoding::Utf8),
        Err(_) => (bytes.iter().map(|&b| b as char).collect(), Encoding::Latin1),
    }
}
