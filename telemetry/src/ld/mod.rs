//! MoTeC's binary `.ld` log, read and written against its documented
//! layout (the layout gotzl/ldparser documents as `ldHead.fmt` and
//! `ldChan.fmt`; checked on the DFR Formula-SAE fixture): a 1762-byte
//! header (pointers, device, date, driver, vehicle, venue, comment), an
//! event, venue and vehicle block, a linked list of 124-byte channel
//! blocks (name, unit, rate, type, scaling) and each channel's samples in
//! one contiguous run. A sample is `(raw / scale * 10^-dec + shift) * mul`.
//!
//! Written here, not with the `motec-i2` crate (0.2): that crate asserts
//! (panics) on a channel with a non-zero shift, decodes sample by sample
//! into an enum, and knows no float64; a team's file must give an error,
//! never a panic, and a race of tens of MB must read at memory speed.

pub mod ldx;
pub(crate) mod read;
mod write;

pub use read::{LdChannel, LdFile, LdHeader};
pub use write::{LdWriteReport, write_ld};

/// The header block's first word.
pub(crate) const MARKER: u32 = 0x40;
/// Where the event block starts (the header's size).
pub(crate) const EVENT_AT: usize = 1762;
/// Size of the event block (name, session, comment, venue pointer).
pub(crate) const EVENT_SIZE: usize = 64 + 64 + 1024 + 2;
/// Size of the venue block (name, reserved, vehicle pointer).
pub(crate) const VENUE_SIZE: usize = 64 + 1034 + 2;
/// Size of the vehicle block (id, reserved, weight, type, comment).
pub(crate) const VEHICLE_SIZE: usize = 64 + 128 + 4 + 32 + 32;
/// Size of one channel block.
pub(crate) const CHANNEL_SIZE: usize = 124;

/// Byte offsets in the header.
pub(crate) mod head {
    pub const CHANNEL_META: usize = 8;
    pub const CHANNEL_DATA: usize = 12;
    pub const EVENT: usize = 36;
    pub const DEVICE_SERIAL: usize = 70;
    pub const DEVICE_TYPE: usize = 74;
    pub const DEVICE_VERSION: usize = 82;
    pub const NUM_CHANNELS: usize = 86;
    pub const DATE: usize = 94;
    pub const TIME: usize = 126;
    pub const DRIVER: usize = 158;
    pub const VEHICLE: usize = 222;
    pub const VENUE: usize = 350;
    pub const SESSION: usize = 1508;
    pub const COMMENT: usize = 1572;
}

/// Byte offsets in a channel block.
pub(crate) mod chan {
    pub const PREV: usize = 0;
    pub const NEXT: usize = 4;
    pub const DATA: usize = 8;
    pub const COUNT: usize = 12;
    pub const ID: usize = 16;
    pub const TYPE: usize = 18;
    pub const SIZE: usize = 20;
    pub const RATE: usize = 22;
    pub const SHIFT: usize = 24;
    pub const MUL: usize = 26;
    pub const SCALE: usize = 28;
    pub const DEC: usize = 30;
    pub const NAME: usize = 32;
    pub const SHORT_NAME: usize = 64;
    pub const UNIT: usize = 72;
}

/// How a channel's samples are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleType {
    /// Signed 16-bit integer.
    I16,
    /// Signed 32-bit integer.
    I32,
    /// IEEE half.
    F16,
    /// IEEE single.
    F32,
    /// IEEE double.
    F64,
}

impl SampleType {
    /// From the block's type and size words (integers are 0, 3 or 5,
    /// floats 7, as files in the wild write them).
    pub fn from_words(kind: u16, size: u16) -> Option<SampleType> {
        Some(match (kind, size) {
            (0 | 3 | 5, 2) => SampleType::I16,
            (0 | 3 | 5, 4) => SampleType::I32,
            (7, 2) => SampleType::F16,
            (7, 4) => SampleType::F32,
            (7, 8) => SampleType::F64,
            _ => return None,
        })
    }

    /// The type and size words.
    pub fn words(self) -> (u16, u16) {
        match self {
            SampleType::I16 => (3, 2),
            SampleType::I32 => (3, 4),
            SampleType::F16 => (7, 2),
            SampleType::F32 => (7, 4),
            SampleType::F64 => (7, 8),
        }
    }

    /// Bytes per sample.
    pub fn size(self) -> usize {
        self.words().1 as usize
    }
}
