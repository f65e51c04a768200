//! Reading a `.ld`: the header and channel blocks with every pointer and
//! size checked against the file, samples decoded a whole run at a time,
//! and the import of the required channels onto one time base (the
//! fastest channel's rate; lap counter and lap time from the `.ldx`
//! beacons when the log has no such channel).

use super::{CHANNEL_SIZE, EVENT_AT, MARKER, SampleType, chan, head};
use crate::channels;
use crate::import::Import;
use crate::layout::Format;
use crate::table::{ChannelMap, TelemetryError};
use crate::text_import::{assemble, column_indices, derive_laps, lap_derivable};
use rayon::prelude::*;

use crate::timebase;

/// What the header says of the session.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LdHeader {
    /// Logger type (`ADL`, `M1` ...).
    pub device: String,
    /// Logger serial number.
    pub serial: u32,
    /// Date as the logger writes it (`16/07/2024`).
    pub date: String,
    /// Time of day (`12:53:53`).
    pub time: String,
    /// Driver or rider.
    pub driver: String,
    /// Vehicle.
    pub vehicle: String,
    /// Venue.
    pub venue: String,
    /// Session.
    pub session: String,
    /// Short comment.
    pub comment: String,
}

/// One channel block.
#[derive(Clone, Debug, PartialEq)]
pub struct LdChannel {
    /// Name.
    pub name: String,
    /// Short name.
    pub short_name: String,
    /// Unit as the logger writes it.
    pub unit: String,
    /// Samples per second.
    pub rate: u16,
    /// Storage type.
    pub kind: SampleType,
    /// Scaling: `(raw / scale * 10^-dec + shift) * mul`.
    pub shift: i16,
    /// Multiplier.
    pub mul: i16,
    /// Divisor.
    pub scale: i16,
    /// Decimal places.
    pub dec: i16,
    /// Number of samples.
    pub count: u32,
    /// Byte offset of the first sample.
    pub data_at: u32,
}

/// A parsed `.ld`: header and channel blocks (samples are decoded on demand
/// from the file's bytes).
#[derive(Clone, Debug, PartialEq)]
pub struct LdFile {
    /// The session.
    pub header: LdHeader,
    /// The channels, in file order.
    pub channels: Vec<LdChannel>,
}

/// True when `bytes` start like a `.ld` (the header's marker word and a
/// header's length).
pub(crate) fn is_ld(bytes: &[u8]) -> bool {
    bytes.len() >= EVENT_AT && u32_at(bytes, 0) == Some(MARKER)
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

/// A NUL-padded string field (Latin-1 beyond ASCII, as MoTeC writes it).
fn str_at(b: &[u8], at: usize, len: usize) -> String {
    let field = b.get(at..at + len).unwrap_or(&[]);
    let end = field.iter().position(|&c| c == 0).unwrap_or(field.len());
    field[..end]
        .iter()
        .map(|&c| c as char)
        .collect::<String>()
        .trim()
        .to_string()
}

impl LdFile {
    /// Parses the header and the channel list; `file` names it in errors.
    pub fn parse(bytes: &[u8], file: &str) -> Result<LdFile, TelemetryError> {
        let bad = |message: String| TelemetryError::Format {
            file: file.into(),
            message,
        };
        if !is_ld(bytes) {
            return Err(bad(format!(
                "not a MoTeC .ld file (no header marker 0x40 in the first {EVENT_AT} bytes)"
            )));
        }
        let header = LdHeader {
            device: str_at(bytes, head::DEVICE_TYPE, 8),
            serial: u32_at(bytes, head::DEVICE_SERIAL).unwrap_or(0),
            date: str_at(bytes, head::DATE, 16),
            time: str_at(bytes, head::TIME, 16),
            driver: str_at(bytes, head::DRIVER, 64),
            vehicle: str_at(bytes, head::VEHICLE, 64),
            venue: str_at(bytes, head::VENUE, 64),
            session: str_at(bytes, head::SESSION, 64),
            comment: str_at(bytes, head::COMMENT, 64),
        };
        let declared = u32_at(bytes, head::NUM_CHANNELS).unwrap_or(0) as usize;
        let mut channels = Vec::new();
        let mut at = u32_at(bytes, head::CHANNEL_META).unwrap_or(0) as usize;
        while at != 0 {
            // A list longer than the blocks the file can hold loops.
            if channels.len() > bytes.len() / CHANNEL_SIZE {
                return Err(bad("the channel list loops".into()));
            }
            let block = bytes.get(at..at + CHANNEL_SIZE).ok_or_else(|| {
                bad(format!(
                    "channel block {} at byte {at} runs past the end of the file ({} bytes)",
                    channels.len() + 1,
                    bytes.len()
                ))
            })?;
            let w16 = |o: usize| u16_at(block, o).unwrap_or(0);
            let name = str_at(block, chan::NAME, 32);
            let (kind_word, size_word) = (w16(chan::TYPE), w16(chan::SIZE));
            let kind = SampleType::from_words(kind_word, size_word).ok_or_else(|| {
                bad(format!(
                    "channel `{name}`: unknown sample type {kind_word} of size {size_word}"
                ))
            })?;
            let c = LdChannel {
                short_name: str_at(block, chan::SHORT_NAME, 8),
                unit: str_at(block, chan::UNIT, 12),
                rate: w16(chan::RATE),
                kind,
                shift: w16(chan::SHIFT) as i16,
                mul: w16(chan::MUL) as i16,
                scale: w16(chan::SCALE) as i16,
                dec: w16(chan::DEC) as i16,
                count: u32_at(block, chan::COUNT).unwrap_or(0),
                data_at: u32_at(block, chan::DATA).unwrap_or(0),
                name,
            };
            let end = c.data_at as usize + c.count as usize * kind.size();
            if end > bytes.len() {
                return Err(bad(format!(
                    "channel `{}`: {} samples from byte {} run past the end of the file ({} bytes)",
                    c.name,
                    c.count,
                    c.data_at,
                    bytes.len()
                )));
            }
            if c.scale == 0 || c.rate == 0 {
                return Err(bad(format!(
                    "channel `{}`: {} is zero",
                    c.name,
                    if c.scale == 0 {
                        "the scale"
                    } else {
                        "the sample rate"
                    }
                )));
            }
            at = u32_at(block, chan::NEXT).unwrap_or(0) as usize;
            channels.push(c);
        }
        if declared != channels.len() {
            return Err(bad(format!(
                "the header declares {declared} channels, the channel list has {}",
                channels.len()
            )));
        }
        Ok(LdFile { header, channels })
    }

    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&LdChannel> {
        self.channels.iter().find(|c| c.name == name)
    }
}

impl LdChannel {
    /// The samples, scaled, from the file's `bytes` (checked by
    /// [`LdFile::parse`]).
    pub fn values(&self, bytes: &[u8]) -> Vec<f64> {
        let size = self.kind.size();
        let start = self.data_at as usize;
        let raw = &bytes[start..start + self.count as usize * size];
        // Division by the exact integer scale * 10^dec (rounded once),
        // not multiplication by an inexact 10^-dec.
        let (div, mul_dec) = if self.dec >= 0 {
            (self.scale as f64 * 10f64.powi(self.dec as i32), 1.0)
        } else {
            (self.scale as f64, 10f64.powi(-i32::from(self.dec)))
        };
        let (shift, mul) = (self.shift as f64, self.mul as f64);
        let plain = div == 1.0 && mul_dec == 1.0 && shift == 0.0 && mul == 1.0;
        let scale = |x: f64| {
            if plain {
                x
            } else {
                (x * mul_dec / div + shift) * mul
            }
        };
        match self.kind {
            SampleType::I16 => raw
                .chunks_exact(2)
                .map(|c| scale(i16::from_le_bytes([c[0], c[1]]) as f64))
                .collect(),
            SampleType::I32 => raw
                .chunks_exact(4)
                .map(|c| scale(i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64))
                .collect(),
            SampleType::F16 => raw
                .chunks_exact(2)
                .map(|c| scale(half(u16::from_le_bytes([c[0], c[1]]))))
                .collect(),
            SampleType::F32 => raw
                .chunks_exact(4)
                .map(|c| scale(f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64))
                .collect(),
            SampleType::F64 => raw
                .chunks_exact(8)
                .map(|c| scale(f64::from_le_bytes(c.try_into().expect("8 bytes"))))
                .collect(),
        }
    }
}

/// An IEEE half as f64.
fn half(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f64;
    sign * match exp {
        0 => frac * 2f64.powi(-24),
        31 if frac == 0.0 => f64::INFINITY,
        31 => f64::NAN,
        e => (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// Imports the `required` channels of a `.ld` (`ldx`: the beacon times of
/// the `.ldx` beside it, if any) onto one time base at the fastest of
/// their rates.
pub(crate) fn import_ld(
    bytes: &[u8],
    file: &str,
    map: &ChannelMap,
    required: &[&str],
    beacons: Vec<f64>,
) -> Result<Import, TelemetryError> {
    let ld = LdFile::parse(bytes, file)?;
    let has = |n: &str| ld.channel(map.column(n)).is_some();
    // Time is the sample index over the rate; the lap channels may come
    // from beacons or the lap counter.
    let derived = |n: &&str| *n == "Time" || lap_derivable(n, &has, !beacons.is_empty(), required);
    let read: Vec<&str> = required.iter().copied().filter(|n| !derived(n)).collect();
    // The channel blocks by name, as a text file's header: one lookup with
    // the same missing and duplicate errors.
    let names: Vec<&str> = ld.channels.iter().map(|c| c.name.as_str()).collect();
    let picked: Vec<&LdChannel> = column_indices(&names, map, &read, file)?
        .into_iter()
        .map(|i| &ld.channels[i])
        .collect();
    // The time base: the fastest rate over the shortest span of the
    // channels read (of all channels, when only derived ones are asked).
    let basis: Vec<&LdChannel> = if picked.is_empty() {
        ld.channels.iter().collect()
    } else {
        picked.clone()
    };
    let rate = basis.iter().map(|c| c.rate).max().unwrap_or(1) as f64;
    let span = basis
        .iter()
        .map(|c| c.count.saturating_sub(1) as f64 / c.rate as f64)
        .fold(f64::INFINITY, f64::min);
    let span = if span.is_finite() { span } else { 0.0 };
    let grid = timebase::grid(0.0, span, rate);
    let mut notes = Vec::new();
    // Channel by channel in parallel (decoding and checking is the read
    // time); the first failing channel in file order is reported.
    let columns: Vec<Vec<f64>> = read
        .par_iter()
        .zip(&picked)
        .map(|(&name, c)| channel_on_grid(bytes, file, name, c, rate, &grid))
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<_, _>>()?;
    let rates: Vec<u16> = picked.iter().map(|c| c.rate).collect();
    if rates.iter().any(|&r| f64::from(r) != rate) {
        let lo = rates.iter().min().copied().unwrap_or(0);
        notes.push(format!(
            "channels at {lo} to {rate} Hz: resampled onto one base of {rate} Hz"
        ));
    }
    let mut named: Vec<(String, Vec<f64>)> =
        read.iter().map(|s| s.to_string()).zip(columns).collect();
    named.push(("Time".into(), grid.clone()));
    let derived = derive_laps(required, &read, &named, &beacons, &mut notes);
    named.extend(derived);
    let telemetry = assemble(named, required);
    let h = &ld.header;
    let meta = [
        ("Device", &h.device),
        ("Date", &h.date),
        ("Time", &h.time),
        ("Driver", &h.driver),
        ("Vehicle", &h.vehicle),
        ("Venue", &h.venue),
        ("Session", &h.session),
        ("Comment", &h.comment),
    ]
    .into_iter()
    .filter(|(_, v)| !v.is_empty())
    .map(|(k, v)| (k.to_string(), v.clone()))
    .collect();
    Ok(Import {
        telemetry,
        format: Format::MotecLd,
        meta,
        beacons,
        notes,
    })
}

/// One channel's samples in the channel's unit, each checked against its
/// plausible range, on the time base `grid` at `rate` Hz.
fn channel_on_grid(
    bytes: &[u8],
    file: &str,
    name: &str,
    c: &LdChannel,
    rate: f64,
    grid: &[f64],
) -> Result<Vec<f64>, TelemetryError> {
    let spec = channels::find(name).expect("required channels are known channels");
    if c.count < 2 {
        return Err(TelemetryError::LdChannel {
            file: file.into(),
            channel: c.name.clone(),
            message: format!("{} samples: too few to use ({name})", c.count),
        });
    }
    let Some((scale, offset)) = channels::affine(&c.unit, spec.unit) else {
        return Err(TelemetryError::LdChannel {
            file: file.into(),
            channel: c.name.clone(),
            message: format!(
                "unit `{}` cannot be converted to `{}` ({name})",
                c.unit, spec.unit
            ),
        });
    };
    let mut v = c.values(bytes);
    // Converted, then checked: two plain loops (vectorised), the error
    // looked up only when there is one.
    for x in v.iter_mut() {
        *x = scale * *x + offset;
    }
    let bad = v
        .iter()
        .fold(false, |bad, y| bad | !(spec.min..=spec.max).contains(y));
    if let Some((i, &y)) = bad
        .then(|| {
            v.iter()
                .enumerate()
                .find(|(_, y)| !(spec.min..=spec.max).contains(*y))
        })
        .flatten()
    {
        return Err(TelemetryError::LdChannel {
            file: file.into(),
            channel: c.name.clone(),
            message: format!(
                "sample {i} (t = {} s): {y} {} is {}outside the plausible range {} .. {} {}",
                i as f64 / c.rate as f64,
                spec.unit,
                if y.is_finite() { "" } else { "not finite, " },
                spec.min,
                spec.max,
                spec.unit
            ),
        });
    }
    if f64::from(c.rate) == rate {
        v.truncate(grid.len());
    } else {
        let t: Vec<f64> = (0..v.len()).map(|i| i as f64 / c.rate as f64).collect();
        v = timebase::onto(&t, &v, grid, timebase::interpolation(name));
    }
    Ok(v)
}
