//! `bike-aim channels FILE`: what a logger file holds (columns, units,
//! which are bike-aim channels, ranges; rate, duration, laps), and which of
//! the channels `identify` needs are missing, before a user runs it.

use std::fmt::Write as _;
use std::path::Path;

use miette::{IntoDiagnostic, Result, miette};

/// Prints the inventory of `file`.
pub fn run(file: &Path) -> Result<()> {
    let bytes = super::read_bytes(file)?;
    let name = file.display().to_string();
    let inv = telemetry::inventory::inventory_of(bytes, &name).map_err(|e| miette!("{e}"))?;
    let mut head = if inv.format == telemetry::Format::MotecLd {
        format!(
            "{name}: {}, {} channels, up to {} samples",
            inv.format.label(),
            inv.columns.len(),
            inv.rows
        )
    } else {
        format!(
            "{name}: {}, {} columns, {} rows, '{}' delimited{}",
            inv.format.label(),
            inv.columns.len(),
            inv.rows,
            inv.delimiter.escape_default(),
            if inv.decimal_comma {
                ", decimal commas"
            } else {
                ""
            }
        )
    };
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
        "  {:<26} {:<8} {:<8} {:>8} {:>14} {:>14} {:>7}",
        "column", "unit", "known", "numbers", "min", "max", "Hz"
    );
    for c in &inv.columns {
        let known = match c.known {
            Some(ch) if ch.unit == c.unit || c.unit.is_empty() => "yes".to_string(),
            Some(ch) => format!("yes ({})", ch.unit),
            None => "-".to_string(),
        };
        let _ = writeln!(
            out,
            "  {:<26} {:<8} {:<8} {:>8} {:>14.6} {:>14.6} {:>7}",
            c.name,
            c.unit,
            known,
            c.numbers,
            c.range.0,
            c.range.1,
            c.rate.map_or(String::new(), |r| format!("{r}"))
        );
    }
    // As identify would look: RaceChrono's own names mapped, a .ld's time
    // implicit, the lap channels derivable from beacons or the lap counter.
    let map = if inv.format == telemetry::Format::RaceChronoV3 {
        telemetry::ChannelMap::racechrono()
    } else {
        telemetry::ChannelMap::default()
    };
    let has = |r: &str| inv.columns.iter().any(|c| c.name == map.column(r));
    let missing: Vec<&str> = identify::prep::REQUIRED
        .iter()
        .copied()
        .filter(|r| !has(r))
        .filter(|r| !(*r == "Time" && inv.format == telemetry::Format::MotecLd))
        .filter(|r| !(*r == "NTime" && has("NLap")))
        .collect();
    let owned: Vec<String> = missing.iter().map(|s| s.to_string()).collect();
    let covered = identify::fallback::covered(&owned);
    let (stand_in, none): (Vec<&str>, Vec<&str>) = missing
        .iter()
        .partition(|r| covered.iter().any(|c| c == *r));
    if missing.is_empty() {
        let _ = writeln!(out, "every channel identify needs is present");
    } else {
        if !none.is_empty() {
            let _ = writeln!(
                out,
                "identify needs {} more channel(s) (or a --map naming them): {}",
                none.len(),
                none.join(", ")
            );
        }
        for r in stand_in {
            let how = identify::fallback::fallback_for(r).map_or("", |f| f.how);
            let _ = writeln!(
                out,
                "{r} is missing: identify would stand in with the {how}"
            );
        }
    }
    match std::io::Write::write_all(&mut std::io::stdout().lock(), out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).into_diagnostic(),
        _ => Ok(()),
    }
}
