//! How a logger export writes its rows: delimiter and decimal mark
//! ([`Dialect`]), the file line of each record ([`LineCounter`], right also
//! after CRLF line ends), and fields as text or numbers.

/// File line numbers of records, from their byte positions (the csv
/// reader's own line count lags by one after CRLF line ends): the line of a
/// record is the line of its first byte that is not a line end.
pub(crate) struct LineCounter<'a> {
    text: &'a [u8],
    at: usize,
    line: u64,
}

impl<'a> LineCounter<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        LineCounter {
            text: text.as_bytes(),
            at: 0,
            line: 1,
        }
    }

    /// The 1-based line of `rec`; records must come in file order.
    pub(crate) fn line_of(&mut self, rec: &csv::ByteRecord) -> u64 {
        let mut b = rec
            .position()
            .map_or(0, |p| p.byte() as usize)
            .min(self.text.len());
        while b < self.text.len() && matches!(self.text[b], b'\n' | b'\r') {
            b += 1;
        }
        if b > self.at {
            self.line += self.text[self.at..b]
                .iter()
                .filter(|&&c| c == b'\n')
                .count() as u64;
            self.at = b;
        }
        self.line
    }
}

/// How a file separates fields and writes decimals: `,` with decimal points
/// (the default), or `;` / tab, possibly with decimal commas (European
/// spreadsheet exports).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dialect {
    pub(crate) delimiter: u8,
    pub(crate) decimal_comma: bool,
}

impl Dialect {
    /// The delimiter that splits a line of the file's head into the most
    /// fields (`,` on a tie; the head, not the first line, because
    /// preambles of key/value rows come first), and decimal commas when the
    /// delimiter is not `,` and lines of the head hold numbers like `1,5`.
    pub(crate) fn detect(text: &str) -> Dialect {
        let head: Vec<&str> = text.lines().take(60).collect();
        let count = |d: char| head.iter().map(|l| l.matches(d).count()).max().unwrap_or(0);
        let delimiter = [b',', b';', b'\t']
            .into_iter()
            .max_by_key(|&d| (count(d as char), d == b','))
            .unwrap_or(b',');
        let decimal_comma = delimiter != b','
            && head.iter().any(|l| {
                l.split(delimiter as char).any(|f| {
                    let f = f.trim();
                    f.contains(',')
                        && !f.contains('.')
                        && f.replacen(',', ".", 1).parse::<f64>().is_ok()
                })
            });
        Dialect {
            delimiter,
            decimal_comma,
        }
    }

    /// A reader of `text`'s records in this dialect (no header handling:
    /// the callers read the names and units rows themselves; rows may
    /// differ in length, which the callers report with their line).
    pub(crate) fn reader<'t>(&self, text: &'t str) -> csv::Reader<&'t [u8]> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(self.delimiter)
            .from_reader(text.as_bytes())
    }

    /// A field as a number in this dialect (surrounding blanks allowed).
    pub(crate) fn number(&self, bytes: &[u8]) -> Option<f64> {
        if self.decimal_comma && bytes.contains(&b',') {
            let t = std::str::from_utf8(bytes.trim_ascii())
                .ok()?
                .replacen(',', ".", 1);
            return t.parse().ok();
        }
        parse_field(bytes)
    }
}

/// Field `i` of a record as text, trimmed (for headers, units and messages).
pub(crate) fn field_text(rec: &csv::ByteRecord, i: usize) -> String {
    String::from_utf8_lossy(rec.get(i).unwrap_or(b"").trim_ascii()).into_owned()
}

/// A CSV field as a number (surrounding blanks allowed); `None` when it is
/// not one.
pub(crate) fn parse_field(bytes: &[u8]) -> Option<f64> {
    // Straight from the bytes (a UTF-8 check per field was a tenth of a
    // race's read time); the whole field must be the number, as with
    // `str::parse` (which also reads `inf` and `NaN`, left to the caller).
    let b = bytes.trim_ascii();
    match fast_float2::parse_partial::<f64, _>(b) {
        Ok((v, n)) if n == b.len() && !b.is_empty() => Some(v),
        _ => std::str::from_utf8(b).ok()?.parse().ok(),
    }
}
