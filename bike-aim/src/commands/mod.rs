//! The jobs behind `bike-aim simulate`, `identify` and `channels`, the
//! output-directory naming they share, and their all-or-nothing results
//! directories ([`staged`]).

pub mod channels;
pub mod identify;
pub mod simulate;
pub mod staged;

use std::path::Path;

use miette::{IntoDiagnostic, Result, WrapErr};

/// The text of `file` in any encoding a logger writes; `-` is standard input.
pub fn read_text(file: &Path) -> Result<String> {
    let bytes = if file == Path::new("-") {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin(), &mut b)
            .into_diagnostic()
            .wrap_err("cannot read standard input")?;
        b
    } else {
        std::fs::read(file)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot read {}", file.display()))?
    };
    Ok(telemetry::text::decode(bytes).0)
}
