//! One entry point for a logger's file, whatever wrote it: the format is
//! detected from the bytes (a `.ld` by its header, text by its preamble and
//! header rows), and the result is the required channels on one time base,
//! with what the reader had to do to get there.

use crate::layout::Format;
use crate::table::{ChannelMap, Telemetry, TelemetryError};

/// A file's telemetry and what is known of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Import {
    /// The required channels, in their order, on one uniform time base.
    pub telemetry: Telemetry,
    /// Which export it was.
    pub format: Format,
    /// Session details of the preamble or header (venue, vehicle, driver, date ...).
    pub meta: Vec<(String, String)>,
    /// Lap beacon times (s), when the file or its `.ldx` has them.
    pub beacons: Vec<f64>,
    /// What the reader did that the user should know (merged rows,
    /// resampling, derived channels), in words.
    pub notes: Vec<String>,
}

/// Imports `bytes` of file `file` (`ldx`: the text of the `.ldx` beside a
/// `.ld`, if any): the `required` channels under the names of `map`. The
/// bytes are only borrowed: a caller may import the same file again.
pub fn import(
    bytes: impl AsRef<[u8]>,
    file: &str,
    map: &ChannelMap,
    required: &[&str],
    ldx: Option<&str>,
) -> Result<Import, TelemetryError> {
    let bytes = bytes.as_ref();
    if crate::ld::read::is_ld(bytes) {
        let beacons = match ldx {
            Some(text) => crate::ld::ldx::beacons(text, &format!("{file}x"))?,
            None => Vec::new(),
        };
        return crate::ld::read::import_ld(bytes, file, map, required, beacons);
    }
    let (text, _) = crate::text::decode_borrowed(bytes);
    crate::text_import::import_text(&text, file, map, required)
}
