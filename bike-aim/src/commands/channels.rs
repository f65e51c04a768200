//! `bike-aim channels FILE`: what a logger file holds (columns, units,
//! which are bike-aim channels, ranges; rate, duration, laps), and which of
//! the channels `identify` needs are missing, before a user runs it.

use std::fmt::Write as _;
use std::path::Path;

use miette::{IntoDiagnostic, Result, miette};

/// Prints the inventory of `file`.
pub fn run(file: &Path) -> Result<()> {
    let text = super::read_text(file)?;
    let name = file.display().to_string();
    let inv = telemetry::inventory::inventory(&text, &name).map_err(|e| miette!("{e}"))?;
    let mut head = format!(
        "{name}: {} columns, {} rows, '{}' delimited{}",
        inv.columns.len(),
        inv.rows,
        inv.delimiter.escape_default(),
        if inv.decimal_comma {
            ", decimal commas"
        } else {
            ""
        }
    );
    if let Some((duration, rate)) = inv.time {
        head.push_str(&format!(", {rate:.1} Hz, {duration:.1} s"));
    }
    if let Some(laps) = inv.laps {
        head.push_str(&format!(", {laps} laps"));
    }
    // One write at the end: a reader that closes the pipe early (`| head`)
    // ends the listing, not the program.
    let mut out = String::new();
    let _ = writeln!(out, "{head}");
    let _ = writeln!(
        out,
        "  {:<18} {:<8} {:<8} {:>8} {:>14} {:>14}",
        "column", "unit", "known", "numbers", "min", "max"
    );
    for c in &inv.columns {
        let known = match c.known {
            Some(ch) if ch.unit == c.unit || c.unit.is_empty() => "yes".to_string(),
            Some(ch) => format!("yes ({})", ch.unit),
            None => "-".to_string(),
        };
        let _ = writeln!(
            out,
            "  {:<18} {:<8} {:<8} {:>8} {:>14.6} {:>14.6}",
            c.name, c.unit, known, c.numbers, c.range.0, c.range.1
        );
    }
    let missing: Vec<&str> = identify::prep::REQUIRED
        .iter()
        .copied()
        .filter(|r| !inv.columns.iter().any(|c| c.name == *r))
        .collect();
    if missing.is_empty() {
        let _ = writeln!(out, "every channel identify needs is present");
    } else {
        let _ = writeln!(
            out,
            "identify needs {} more channel(s) (or a --map naming them): {}",
            missing.len(),
            missing.join(", ")
        );
    }
    match std::io::Write::write_all(&mut std::io::stdout().lock(), out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).into_diagnostic(),
        _ => Ok(()),
    }
}
