//! The jobs behind `bike-aim simulate`, `identify`, `channels` and `linearise`, the
//! output-directory naming they share, and their all-or-nothing results
//! directories ([`staged`]).

pub mod channels;
pub mod identify;
pub mod linearise;
pub mod simulate;
pub mod staged;

use std::path::Path;

use miette::{IntoDiagnostic, Result, WrapErr};

/// The bytes of `file`; `-` is standard input.
pub fn read_bytes(file: &Path) -> Result<Vec<u8>> {
    if file == Path::new("-") {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin(), &mut b)
            .into_diagnostic()
            .wrap_err("cannot read standard input")?;
        Ok(b)
    } else {
        std::fs::read(file)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot read {}", file.display()))
    }
}

/// The text of `file` in any encoding a logger writes; `-` is standard input.
pub fn read_text(file: &Path) -> Result<String> {
    Ok(telemetry::text::decode(read_bytes(file)?).0)
}

/// The text of the `.ldx` beside `file` (MoTeC's lap beacons), if there is one.
pub fn ldx_beside(file: &Path) -> Result<Option<String>> {
    let ldx = file.with_extension("ldx");
    if file == Path::new("-") || !ldx.is_file() {
        return Ok(None);
    }
    std::fs::read_to_string(&ldx)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot read {}", ldx.display()))
        .map(Some)
}
