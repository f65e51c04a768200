//! The fast path of the text import: sample rows without quotes (every
//! logger's), split and parsed in one pass over their bytes. Only the
//! required fields are parsed; a field in the common form of a logger's
//! numbers (`-12.345`) is read by [`plain_decimal`], anything else (blanks,
//! exponents, decimal commas, text) by the dialect's general parser, so the
//! values and the errors are those of the csv reader's path.

use super::Rows;
use crate::table::TelemetryError;

/// Powers of ten that are exact in an f64 (10^22 is the largest).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The number `[-+]digits[.digits]` at the start of `b` and the bytes it
/// takes, when it can be read exactly by integer arithmetic: the digits as
/// an integer `m <= 2^53` (exact in an f64) over `10^k`, `k <= 22` (exact
/// too), so the one IEEE division rounds correctly, the same value as any
/// correct parser's (Clinger's fast path). `None` for every other form,
/// which the general parser reads.
#[inline]
pub(crate) fn plain_decimal(b: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let negative = match b.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let (int_digits, mut m) = digits(&b[i..], 0)?;
    if int_digits == 0 {
        return None;
    }
    i += int_digits;
    let mut k = 0;
    if b.get(i) == Some(&b'.') {
        (k, m) = digits(&b[i + 1..], m)?;
        if k == 0 || k > 22 {
            return None;
        }
        i += 1 + k;
    }
    if m > 1 << 53 {
        return None;
    }
    let v = m as f64 / POW10[k];
    Some((if negative { -v } else { v }, i))
}

/// One required column's unit conversion and plausible range, side by side
/// (read for every value).
#[derive(Clone, Copy)]
struct Accept {
    scale: f64,
    offset: f64,
    min: f64,
    max: f64,
}

/// The decimal digits at the start of `b` appended to `m`: how many, and
/// the new integer; `None` when it overflows.
#[inline]
fn digits(b: &[u8], mut m: u64) -> Option<(usize, u64)> {
    let mut n = 0;
    while let Some(&c) = b.get(n) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m.checked_mul(10)?.checked_add(d as u64)?;
        n += 1;
    }
    Some((n, m))
}

impl Rows<'_> {
    /// The rows of two plain parts (`first`, from file line `base`, then
    /// `second`, from `base_2`), parsed in parallel straight into one set
    /// of columns: each part fills its own share, sized by its line count;
    /// the first error in file order is reported.
    pub(super) fn parse_plain_halves(
        &self,
        first: &str,
        second: &str,
        base: u64,
        base_2: u64,
        affine: &[(f64, f64)],
    ) -> Result<(Vec<Vec<f64>>, Vec<u64>), TelemetryError> {
        let lines_of = |p: &str| memchr::memchr_iter(b'\n', p.as_bytes()).count() + 1;
        let (n1, n2) = (lines_of(first), lines_of(second));
        let mut columns: Vec<Vec<f64>> = vec![vec![0.0; n1 + n2]; self.cols.len()];
        let (mut out_1, mut out_2): (Vec<&mut [f64]>, Vec<&mut [f64]>) =
            columns.iter_mut().map(|c| c.split_at_mut(n1)).unzip();
        let (r1, r2) = rayon::join(
            || self.parse_plain(first, base, affine, &mut out_1),
            || self.parse_plain(second, base_2, affine, &mut out_2),
        );
        let (mut lines, l2) = (r1?, r2?);
        let (rows_1, rows_2) = (lines.len(), l2.len());
        for c in &mut columns {
            // Empty lines are no rows: close the gap between the shares.
            c.copy_within(n1..n1 + rows_2, rows_1);
            c.truncate(rows_1 + rows_2);
        }
        lines.extend(l2);
        Ok((columns, lines))
    }

    /// The rows of `part` without quotes, whose first line is line `base`
    /// of the file, into `out` (one slice per required column, a place per
    /// line of `part`); the file line of each row. Lines are found by byte
    /// search, the fields of each row walked once and only the required
    /// ones parsed; the same checks and file lines as the csv reader's path
    /// (empty lines skipped, CR before LF dropped).
    fn parse_plain(
        &self,
        part: &str,
        base: u64,
        affine: &[(f64, f64)],
        out: &mut [&mut [f64]],
    ) -> Result<Vec<u64>, TelemetryError> {
        let d = self.dialect.delimiter;
        let mut lines = Vec::with_capacity(out.first().map_or(0, |c| c.len()));
        // The required column each field of a row goes to.
        let mut wanted: Vec<Option<usize>> = vec![None; self.width];
        for (k, &i) in self.cols.iter().enumerate() {
            wanted[i] = Some(k);
        }
        let accept: Vec<Accept> = (0..self.cols.len())
            .map(|k| Accept {
                scale: affine[k].0,
                offset: affine[k].1,
                min: self.specs[k].min,
                max: self.specs[k].max,
            })
            .collect();
        for (line, raw) in (base..).zip(memchr_lines(part.as_bytes())) {
            let row = raw.strip_suffix(b"\r").unwrap_or(raw);
            if row.is_empty() {
                continue;
            }
            let r = lines.len();
            let mut at = 0;
            for (i, want) in wanted.iter().enumerate() {
                if i > 0 {
                    // `at` is on the delimiter ending the previous field.
                    if at == row.len() {
                        return Err(self.row_length(line, i));
                    }
                    at += 1;
                }
                let rest = &row[at..];
                let Some(k) = *want else {
                    at += rest.iter().position(|&b| b == d).unwrap_or(rest.len());
                    continue;
                };
                let (v, n) = match plain_decimal(rest) {
                    Some((v, n)) if rest.get(n).is_none_or(|&b| b == d) => (v, n),
                    _ => {
                        let n = rest.iter().position(|&b| b == d).unwrap_or(rest.len());
                        let field = &rest[..n];
                        let v = self
                            .dialect
                            .number(field)
                            .ok_or_else(|| self.bad_value(line, k, field, true))?;
                        (v, n)
                    }
                };
                let a = accept[k];
                let y = a.scale * v + a.offset;
                if !(v.is_finite() && y >= a.min && y <= a.max) {
                    // The error, in the words of the csv reader's path.
                    self.checked(k, v, line, &rest[..n], affine)?;
                }
                out[k][r] = y;
                at += n;
            }
            if at != row.len() {
                let found = self.width + row[at..].iter().filter(|&&b| b == d).count();
                return Err(self.row_length(line, found));
            }
            lines.push(line);
        }
        Ok(lines)
    }

    fn row_length(&self, line: u64, found: usize) -> TelemetryError {
        TelemetryError::RowLength {
            file: self.file.into(),
            line,
            found,
            expected: self.width,
        }
    }
}

/// The lines of `bytes` (without their LF), found by vectorised search.
fn memchr_lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut at = 0;
    let mut done = false;
    std::iter::from_fn(move || {
        if done {
            return None;
        }
        match memchr::memchr(b'\n', &bytes[at..]) {
            Some(i) => {
                let line = &bytes[at..at + i];
                at += i + 1;
                Some(line)
            }
            None => {
                done = true;
                Some(&bytes[at..])
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::plain_decimal;

    /// Every value the fast path reads is the standard library's parse of
    /// the same text, bit for bit (an independent, correctly rounded
    /// parser), over a sweep of logger-like numbers and the edges of the
    /// exact range.
    #[test]
    fn plain_decimals_equal_the_standard_parse() {
        let mut texts: Vec<String> = vec![
            "0".into(),
            "-0".into(),
            "-0.0".into(),
            "+3.25".into(),
            "9007199254740992".into(),
            "0.9007199254740992".into(),
            "0.0000000000000000000001".into(),
            "41.5712345".into(),
        ];
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 16) as u32 + 1;
            let m = x >> 8 & ((1 << 53) - 1);
            let m = m % 10u64.pow(digits.min(15));
            let k = ((x >> 4) % 23) as usize;
            let s = format!("{m}");
            let s = if k == 0 {
                s
            } else if s.len() > k {
                format!("{}.{}", &s[..s.len() - k], &s[s.len() - k..])
            } else {
                format!("0.{}{}", "0".repeat(k - s.len()), s)
            };
            texts.push(if x & 1 == 1 { format!("-{s}") } else { s });
        }
        for t in &texts {
            let (v, n) = plain_decimal(t.as_bytes()).unwrap_or_else(|| panic!("{t}"));
            assert_eq!(n, t.len(), "{t}");
            let want: f64 = t.parse().unwrap();
            assert_eq!(v.to_bits(), want.to_bits(), "{t}");
        }
    }

    /// Forms outside the exact range or the plain form are left to the
    /// general parser, and a number stops at the first byte not its own.
    #[test]
    fn other_forms_are_left_to_the_general_parser() {
        for t in [
            "",
            "-",
            ".5",
            "1.",
            " 1",
            "9007199254740993",
            "12345678901234567890123",
            "1.00000000000000000000001",
        ] {
            assert_eq!(plain_decimal(t.as_bytes()), None, "{t:?}");
        }
        assert_eq!(plain_decimal(b"1.5e3"), Some((1.5, 3)));
        assert_eq!(plain_decimal(b"-2,5"), Some((-2.0, 2)));
        assert_eq!(plain_decimal(b"7 "), Some((7.0, 1)));
    }
}
