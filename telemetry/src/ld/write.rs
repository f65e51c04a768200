//! Writing a `.ld` of uniformly sampled telemetry, so a simulated race
//! opens in MoTeC i2. Each channel is stored as loggers store it, a scaled
//! integer, with the fewest decimal places that hold every sample to a
//! millionth of its last digit (the simulated logger quantises every
//! channel to a power of ten, so nothing is lost); a channel no integer
//! scaling holds is stored as float32 and named in the report.

use std::io::{self, Write};

use super::{
    CHANNEL_SIZE, EVENT_AT, EVENT_SIZE, LdHeader, MARKER, SampleType, VEHICLE_SIZE, VENUE_SIZE,
    chan, head,
};
use crate::table::Telemetry;
use crate::timebase::median;

/// What the writer had to round.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LdWriteReport {
    /// Channels stored as float32 (about 7 significant digits).
    pub float32: Vec<String>,
    /// The sample rate written (Hz).
    pub rate: u16,
}

/// The storage of one channel: raw integers and their decimal places, or
/// float32.
enum Stored {
    Int { raw: Vec<i32>, dec: i16, wide: bool },
    Float(Vec<f32>),
}

/// The fewest decimal places (0..=9) at which every value is an integer
/// number of steps to a millionth of a step and fits an i32.
fn integer_storage(v: &[f64]) -> Stored {
    for dec in 0..=9i16 {
        let k = 10f64.powi(dec as i32);
        let fits = v.iter().all(|&x| {
            let r = (x * k).round();
            r.abs() <= i32::MAX as f64 && (x * k - r).abs() <= 1e-6
        });
        if fits {
            let raw: Vec<i32> = v.iter().map(|&x| (x * k).round() as i32).collect();
            let wide = raw
                .iter()
                .any(|&r| r < i16::MIN as i32 || r > i16::MAX as i32);
            return Stored::Int { raw, dec, wide };
        }
    }
    Stored::Float(v.iter().map(|&x| x as f32).collect())
}

fn put(buf: &mut [u8], at: usize, bytes: &[u8]) {
    buf[at..at + bytes.len()].copy_from_slice(bytes);
}

/// A NUL-padded ASCII field of `len` bytes (longer text is cut, non-ASCII
/// characters become `?`).
fn put_str(buf: &mut [u8], at: usize, len: usize, s: &str) {
    for (i, c) in s.chars().take(len - 1).enumerate() {
        buf[at + i] = if c.is_ascii() { c as u8 } else { b'?' };
    }
}

/// Writes `tel` (which must have a uniform `Time` channel, in s) as a `.ld`
/// with the session of `header`; every other channel becomes a channel
/// block at the rate of `Time`.
pub fn write_ld<W: Write>(
    mut w: W,
    tel: &Telemetry,
    header: &LdHeader,
) -> io::Result<LdWriteReport> {
    let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
    let t = tel
        .column("Time")
        .ok_or_else(|| invalid("a .ld needs a Time channel".into()))?;
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let step = median(&steps).ok_or_else(|| invalid("a .ld needs two samples or more".into()))?;
    let rate = (1.0 / step).round();
    if !(1.0..=u16::MAX as f64).contains(&rate)
        || steps
            .iter()
            .any(|s| (s - step).abs() > 1e-6 * step.max(1e-3))
    {
        return Err(invalid(format!(
            "Time is not uniform at a whole rate in Hz (median step {step} s)"
        )));
    }
    let chans: Vec<usize> = (0..tel.names.len())
        .filter(|&i| tel.names[i] != "Time")
        .collect();
    let n = chans.len();
    let meta_at = EVENT_AT + EVENT_SIZE + VENUE_SIZE + VEHICLE_SIZE;
    let data_at = meta_at + n * CHANNEL_SIZE;
    let stored: Vec<Stored> = chans
        .iter()
        .map(|&i| integer_storage(&tel.columns[i]))
        .collect();
    let mut report = LdWriteReport {
        float32: Vec::new(),
        rate: rate as u16,
    };
    let mut buf = vec![0u8; data_at];
    put(&mut buf, 0, &MARKER.to_le_bytes());
    put(
        &mut buf,
        head::CHANNEL_META,
        &(meta_at as u32).to_le_bytes(),
    );
    put(
        &mut buf,
        head::CHANNEL_DATA,
        &(data_at as u32).to_le_bytes(),
    );
    put(&mut buf, head::EVENT, &(EVENT_AT as u32).to_le_bytes());
    // Three words every logger writes here (1, 0x4240, 15).
    put(&mut buf, 64, &[1, 0, 0x40, 0x42, 0x0f, 0]);
    put(&mut buf, head::DEVICE_SERIAL, &header.serial.to_le_bytes());
    put_str(
        &mut buf,
        head::DEVICE_TYPE,
        8,
        if header.device.is_empty() {
            "ADL"
        } else {
            &header.device
        },
    );
    put(&mut buf, head::DEVICE_VERSION, &420u16.to_le_bytes());
    put(&mut buf, head::NUM_CHANNELS, &(n as u32).to_le_bytes());
    put_str(&mut buf, head::DATE, 16, &header.date);
    put_str(&mut buf, head::TIME, 16, &header.time);
    put_str(&mut buf, head::DRIVER, 64, &header.driver);
    put_str(&mut buf, head::VEHICLE, 64, &header.vehicle);
    put_str(&mut buf, head::VENUE, 64, &header.venue);
    put_str(&mut buf, head::SESSION, 64, &header.session);
    put_str(&mut buf, head::COMMENT, 64, &header.comment);
    // Event, venue and vehicle blocks, each pointing to the next.
    let venue_at = EVENT_AT + EVENT_SIZE;
    let vehicle_at = venue_at + VENUE_SIZE;
    put_str(&mut buf, EVENT_AT, 64, &header.session);
    put_str(&mut buf, EVENT_AT + 64, 64, &header.session);
    put_str(&mut buf, EVENT_AT + 128, 1024, &header.comment);
    put(&mut buf, EVENT_AT + 1152, &(venue_at as u16).to_le_bytes());
    put_str(&mut buf, venue_at, 64, &header.venue);
    put(
        &mut buf,
        venue_at + 64 + 1034,
        &(vehicle_at as u16).to_le_bytes(),
    );
    put_str(&mut buf, vehicle_at, 64, &header.vehicle);
    let mut at_data = data_at;
    for (k, (&i, s)) in chans.iter().zip(&stored).enumerate() {
        let at = meta_at + k * CHANNEL_SIZE;
        let prev = if k == 0 { 0 } else { at - CHANNEL_SIZE };
        let next = if k + 1 == n { 0 } else { at + CHANNEL_SIZE };
        let (kind, dec) = match s {
            Stored::Int { dec, wide, .. } => (
                if *wide {
                    SampleType::I32
                } else {
                    SampleType::I16
                },
                *dec,
            ),
            Stored::Float(_) => {
                report.float32.push(tel.names[i].clone());
                (SampleType::F32, 0)
            }
        };
        let count = tel.columns[i].len();
        put(&mut buf, at + chan::PREV, &(prev as u32).to_le_bytes());
        put(&mut buf, at + chan::NEXT, &(next as u32).to_le_bytes());
        put(&mut buf, at + chan::DATA, &(at_data as u32).to_le_bytes());
        put(&mut buf, at + chan::COUNT, &(count as u32).to_le_bytes());
        put(
            &mut buf,
            at + chan::ID,
            &(0x2ee1u16 + k as u16).to_le_bytes(),
        );
        let (kw, sw) = kind.words();
        put(&mut buf, at + chan::TYPE, &kw.to_le_bytes());
        put(&mut buf, at + chan::SIZE, &sw.to_le_bytes());
        put(&mut buf, at + chan::RATE, &(rate as u16).to_le_bytes());
        put(&mut buf, at + chan::SHIFT, &0i16.to_le_bytes());
        put(&mut buf, at + chan::MUL, &1i16.to_le_bytes());
        put(&mut buf, at + chan::SCALE, &1i16.to_le_bytes());
        put(&mut buf, at + chan::DEC, &dec.to_le_bytes());
        put_str(&mut buf, at + chan::NAME, 32, &tel.names[i]);
        put_str(&mut buf, at + chan::SHORT_NAME, 8, &tel.names[i]);
        put_str(&mut buf, at + chan::UNIT, 12, &tel.units[i]);
        at_data += count * kind.size();
    }
    w.write_all(&buf)?;
    let mut data = Vec::new();
    for s in &stored {
        data.clear();
        match s {
            Stored::Int {
                raw, wide: true, ..
            } => raw.iter().for_each(|r| data.extend(r.to_le_bytes())),
            Stored::Int {
                raw, wide: false, ..
            } => raw
                .iter()
                .for_each(|&r| data.extend((r as i16).to_le_bytes())),
            Stored::Float(v) => v.iter().for_each(|x| data.extend(x.to_le_bytes())),
        }
        w.write_all(&data)?;
    }
    w.flush()?;
    Ok(report)
}
