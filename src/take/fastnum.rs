//! Fast paths for the CSV reader's hot loop (docs/benchmarks.md): number cells parsed straight from bytes, and
//! unquoted records split without the `csv` crate's state machine. Each one either gives exactly what the
//! general code gives or declines (`None`), and the caller then runs the general code, so results and error
//! messages are those of the general code by construction (tests below and in `csv.rs` compare the two).

/// Powers of ten exactly representable as f64 (10^22 < 2^53 * 2^22 is the largest).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `parse_cell` for the common case: a plain decimal (`-0.02725028`, `37097008.0672`, `1e-3`) whose digits fit
/// in 2^53 and whose power of ten is exact (|e| <= 22). Then `m * 10^e` (or `m / 10^-e`) is one correctly
/// rounded IEEE operation on exact operands, which is the correctly rounded value `str::parse::<f64>` returns
/// (its own first fast path, Clinger's). An empty cell is missing (NaN), as in `parse_cell`. Anything else
/// (more digits, `inf`, `nan`, stray bytes, not UTF-8) returns None.
#[inline]
pub fn parse_f64(cell: &[u8]) -> Option<f64> {
    parse_f64_in::<b','>(cell)
}

/// [`parse_f64`] for a file whose fields are separated by `D` (`,`, `;` or tab). Where the delimiter is not a
/// comma, a comma in a number is its decimal separator (spreadsheets in most European locales write `0,25`),
/// as the general code reads it (`csv::parse_cell_in`); a point still is one.
#[inline]
pub fn parse_f64_in<const D: u8>(cell: &[u8]) -> Option<f64> {
    match parse_at::<D>(cell, 0, cell.len()) {
        Some((v, q)) if q == cell.len() => Some(v),
        _ => None,
    }
}

/// The unquoted records of `bytes` (no `"` anywhere), from `pos` on, as the `csv` crate configured like
/// `csv::parse` (flexible, `#` comments, CR / LF / CRLF terminators) yields them, each with the line it starts
/// on. A record ends at its first `\r` or `\n`; a `\n` after a `\r` is read with the next record. Blank lines
/// and `#` lines at the start of a record are skipped (a comment runs to the next `\n`). The caller checks first
/// that the bytes hold no quote.
pub struct Records<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

/// From `pos` on line `line`, past the line ends, blank lines and `#` comments before a record: where the
/// record starts and its line (`None` at the end of the bytes).
fn skip_to_record(b: &[u8], mut pos: usize, mut line: usize) -> Option<(usize, usize)> {
    loop {
        match b.get(pos) {
            None => return None,
            Some(b'\n') => {
                line += 1;
                pos += 1;
            }
            Some(b'\r') => pos += 1,
            Some(b'#') => {
                pos += memchr::memchr(b'\n', &b[pos..])? + 1;
                line += 1;
            }
            Some(_) => return Some((pos, line)),
        }
    }
}

/// The line a record read by the `csv` crate starts on. The crate reports the record's position as where it
/// began reading: the end of the previous record, so a CRLF file's `\n` and any blank or `#` lines before the
/// record lie between, and on a CRLF file (every Windows spreadsheet's) each row's line would be one low.
/// `pos` is that position (`None`: 0).
pub fn record_line(bytes: &[u8], pos: Option<&::csv::Position>) -> usize {
    pos.map_or(0, |p| {
        let (at, line) = (p.byte() as usize, p.line() as usize);
        skip_to_record(bytes, at.min(bytes.len()), line).map_or(line, |(_, l)| l)
    })
}

impl<'a> Records<'a> {
    pub fn new(bytes: &'a [u8], pos: usize, line: usize) -> Self {
        Records { bytes, pos, line }
    }

    /// The next record: (its line, its bytes without the terminator).
    #[cfg(test)]
    pub fn next_record(&mut self) -> Option<(usize, &'a [u8])> {
        self.next_range()
            .map(|(line, a, b)| (line, &self.bytes[a..b]))
    }

    /// [`Records::next_record`] as (line, start, end) offsets into the bytes; `end` is the terminator's offset
    /// (or the length).
    pub fn next_range(&mut self) -> Option<(usize, usize, usize)> {
        let b = self.bytes;
        let Some((pos, line)) = skip_to_record(b, self.pos, self.line) else {
            self.pos = b.len();
            return None;
        };
        (self.pos, self.line) = (pos, line);
        let start = self.pos;
        match memchr::memchr2(b'\n', b'\r', &b[start..]) {
            Some(k) => {
                self.pos = start + k + 1;
                if b[start + k] == b'\n' {
                    self.line += 1;
                }
                Some((line, start, start + k))
            }
            None => {
                self.pos = b.len();
                Some((line, start, b.len()))
            }
        }
    }
}

const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// The value of eight decimal digits held as byte values 0..=9, first digit in the lowest byte (Lemire's SWAR
/// conversion).
#[inline(always)]
fn swar8(mut x: u64) -> u64 {
    x = (x.wrapping_mul(10)).wrapping_add(x >> 8) & 0x00FF_00FF_00FF_00FF;
    x = (x.wrapping_mul(100)).wrapping_add(x >> 16) & 0x0000_FFFF_0000_FFFF;
    (x.wrapping_mul(10000)).wrapping_add(x >> 32) & 0xFFFF_FFFF
}

/// Decimal digits of `b` from `*p` into `mant` (wrapping: callers refuse more than 19), up to eight per step:
/// the leading run of digit bytes in a word is found by bit tricks, shifted to the top and converted at once.
/// Reads up to 8 bytes past the digits (never past `b`): the bytes after a cell are the rest of the line.
#[inline(always)]
fn digits_at(b: &[u8], p: &mut usize, mant: &mut u64) -> usize {
    let start = *p;
    while let Some(w) = b.get(*p..*p + 8) {
        let mut a = [0u8; 8];
        a.copy_from_slice(w);
        let v = u64::from_le_bytes(a);
        // A byte's top bit is set in lo | hi unless it is in b'0'..=b'9'. Borrows and carries only run upward
        // from a byte that is not a digit, so the run of digits below the first such byte reads exactly.
        let lo = v.wrapping_sub(0x3030_3030_3030_3030);
        let hi = v.wrapping_add(0x4646_4646_4646_4646);
        let m = (lo | hi) & 0x8080_8080_8080_8080;
        let k = if m == 0 {
            8
        } else {
            (m.trailing_zeros() / 8) as usize
        };
        if k == 0 {
            return *p - start;
        }
        *mant = mant
            .wrapping_mul(POW10_U64[k])
            .wrapping_add(swar8(lo << (8 * (8 - k))));
        *p += k;
        if k < 8 {
            return *p - start;
        }
    }
    while let Some(&c) = b.get(*p) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mant = mant.wrapping_mul(10).wrapping_add(d as u64);
        *p += 1;
    }
    *p - start
}

/// [`parse_f64_in`] of the cell that starts at `b[p]` and ends at the next delimiter `D` or at `end` (its
/// record's end), read in place: the value and the offset just after the cell's text, which the caller checks
/// is that delimiter or `end` (otherwise the cell has more in it and the general code must read it). Same
/// grammar, same results. `D` is a constant so the comma files' loop is the one it always was.
#[inline]
pub fn parse_at<const D: u8>(b: &[u8], mut p: usize, end: usize) -> Option<(f64, usize)> {
    // Blanks around a number are skipped, except the delimiter itself (a tab in a tab-separated file).
    let blank = |c: u8| (c == b' ' || c == b'\t') && c != D;
    while p < end && blank(b[p]) {
        p += 1;
    }
    if p >= end || b[p] == D {
        return Some((f64::NAN, p));
    }
    let neg = b[p] == b'-';
    if neg || b[p] == b'+' {
        p += 1;
    }
    let mut mant = 0u64;
    let int_digits = digits_at(b, &mut p, &mut mant);
    let mut frac_digits = 0;
    if p < end && (b[p] == b'.' || (D != b',' && b[p] == b',')) {
        p += 1;
        frac_digits = digits_at(b, &mut p, &mut mant);
    }
    let nd = int_digits + frac_digits;
    if nd == 0 || nd > 19 || p > end {
        return None;
    }
    let mut exp = -(frac_digits as i64);
    if p < end && (b[p] == b'e' || b[p] == b'E') {
        p += 1;
        let eneg = p < end && b[p] == b'-';
        if p < end && (b[p] == b'-' || b[p] == b'+') {
            p += 1;
        }
        let mut e: i64 = 0;
        let s0 = p;
        while p < end && b[p].is_ascii_digit() {
            e = e * 10 + (b[p] - b'0') as i64;
            p += 1;
            if p - s0 > 4 {
                return None;
            }
        }
        if p == s0 {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    while p < end && blank(b[p]) {
        p += 1;
    }
    if mant > (1u64 << 53) {
        return None;
    }
    let m = mant as f64; // exact: mant <= 2^53
    let v = if mant == 0 {
        0.0
    } else if (0..=22).contains(&exp) {
        m * POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        m / POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some((if neg { -v } else { v }, p))
}

/// One unquoted record `b[start..end]` read by a plan (`slot_of[c]`: where column c's number goes, None to
/// skip it) into `vals`. Returns false, having read nothing the caller keeps, when the row needs the general
/// code: a cell the fast grammar does not take, or a field count that is not `width` (blank and ragged rows,
/// whose handling and messages are the general code's).
pub fn read_row<const D: u8>(
    b: &[u8],
    start: usize,
    end: usize,
    slot_of: &[Option<u32>],
    width: usize,
    vals: &mut [f64],
) -> bool {
    let mut p = start;
    let mut c = 0usize;
    loop {
        match slot_of.get(c).copied().flatten() {
            Some(slot) => match parse_at::<D>(b, p, end) {
                Some((v, q)) => {
                    match vals.get_mut(slot as usize) {
                        Some(x) => *x = v,
                        None => return false,
                    }
                    p = q;
                }
                None => return false,
            },
            None => {
                p = memchr::memchr(D, &b[p..end]).map_or(end, |k| p + k);
            }
        }
        if p >= end {
            break;
        }
        if b[p] != D {
            return false;
        }
        p += 1;
        c += 1;
    }
    // Fields up to the last one holding something other than whitespace, as the general code counts them.
    let mut q = end;
    let mut commas_after = 0;
    while q > start {
        let x = b[q - 1];
        if x == D {
            commas_after += 1;
        } else if !x.is_ascii_whitespace() {
            break;
        }
        q -= 1;
    }
    q > start && c + 1 - commas_after == width
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slow(s: &[u8]) -> Option<f64> {
        std::str::from_utf8(s)
            .ok()
            .and_then(crate::take::csv::parse_cell)
    }

    fn same(s: &[u8]) {
        if let Some(v) = parse_f64(s) {
            let w = slow(s).unwrap_or_else(|| {
                panic!("{:?} parsed fast, not slow", String::from_utf8_lossy(s))
            });
            assert!(
                v.to_bits() == w.to_bits() || (v.is_nan() && w.is_nan()),
                "{:?}: {v:e} vs {w:e}",
                String::from_utf8_lossy(s)
            );
        }
    }

    #[test]
    fn fast_numbers_equal_std_parse() {
        for s in [
            "0",
            "-0",
            "+0",
            "1",
            "-1",
            "0.5",
            ".5",
            "5.",
            "-.5",
            " 1.25 ",
            "\t3\t",
            "",
            "  ",
            "1e3",
            "1E-3",
            "-2.5e+2",
            "37097008.0672",
            "-0.02725028",
            "3.284429",
            "9007199254740992",
            "9007199254740993",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "0.000000000000000000001",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890",
            "00000000000000000000001.5",
            "1.",
            "e5",
            ".",
            "-",
            "+",
            "1e",
            "1e+",
            "1x",
            "nan",
            "inf",
            "-inf",
            "NaN",
            "1,5",
            "1 2",
            "0x10",
            "1_000",
            "١",
            "\u{b}1",
            "1e99999",
        ] {
            same(s.as_bytes());
        }
        // Random decimals in the shapes sensors write.
        let mut state = 0x9E3779B97F4A7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let r = next();
            let int = (r >> 20) % 10u64.pow((r % 9) as u32 + 1);
            let frac_digits = ((r >> 8) % 12) as usize;
            let frac = next() % 10u64.pow(frac_digits as u32);
            let sign = if r & 1 == 1 { "-" } else { "" };
            let s = if frac_digits > 0 {
                format!("{sign}{int}.{frac:0frac_digits$}")
            } else {
                format!("{sign}{int}")
            };
            same(s.as_bytes());
            let e = (next() % 60) as i64 - 30;
            same(format!("{s}e{e}").as_bytes());
            // f64 values printed by Rust itself (shortest round trip), as footplant's own writers do.
            let x = f64::from_bits(next());
            if x.is_finite() {
                same(format!("{x}").as_bytes());
                same(format!("{x:.6}").as_bytes());
            }
        }
    }

    // Records that are not blank (all the reader keeps; the csv crate also yields an empty record for a `#`
    // comment that ends the file without a newline, which the reader skips as blank).
    fn kept(v: Vec<(usize, Vec<u8>)>) -> Vec<(usize, Vec<u8>)> {
        v.into_iter()
            .filter(|(_, r)| !r.iter().all(|b| b.is_ascii_whitespace() || *b == b','))
            .collect()
    }

    /// Fewer than `max_len` bytes drawn from `alphabet`: a xorshift step of `state` picks the length and seeds
    /// an LCG for the bytes (deterministic, no `rand` dependency).
    fn random_bytes(state: &mut u64, alphabet: &[u8], max_len: u64) -> Vec<u8> {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        let mut s = *state;
        (0..*state % max_len)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                alphabet[(s >> 33) as usize % alphabet.len()]
            })
            .collect()
    }

    #[test]
    fn in_place_cells_equal_cell_parsing() {
        // A cell read where it lies in its line (bytes after it readable) gives what the cell alone gives.
        let mut state = 0x51_7CC1_B727_220Au64;
        let alphabet = b"0123456789012345678901234567890123456789..--+eE \t,xn";
        for _ in 0..100_000 {
            let mut line = random_bytes(&mut state, alphabet, 24);
            let end = line.len();
            line.extend_from_slice(b"\n1234567890");
            let cell_end = memchr::memchr(b',', &line[..end]).unwrap_or(end);
            let whole = parse_f64(&line[..cell_end]);
            let at = parse_at::<b','>(&line, 0, end)
                .filter(|&(_, q)| q == cell_end)
                .map(|(v, _)| v);
            assert_eq!(
                whole.map(f64::to_bits),
                at.map(f64::to_bits),
                "{:?}",
                String::from_utf8_lossy(&line[..end])
            );
        }
    }

    fn csv_records(data: &[u8]) -> Vec<(usize, Vec<u8>)> {
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .from_reader(data);
        let mut rec = ::csv::ByteRecord::new();
        let mut out = Vec::new();
        while rdr.read_byte_record(&mut rec).unwrap() {
            let line = record_line(data, rec.position());
            out.push((line, rec.iter().collect::<Vec<_>>().join(&b","[..])));
        }
        out
    }

    fn fast_records(data: &[u8]) -> Vec<(usize, Vec<u8>)> {
        let mut r = Records::new(data, 0, 1);
        let mut out = Vec::new();
        while let Some((line, rec)) = r.next_record() {
            out.push((line, rec.to_vec()));
        }
        out
    }

    #[test]
    fn records_split_like_the_csv_crate() {
        let cases: &[&[u8]] = &[
            b"h,a\n1,2\n3,4\n",
            b"h,a\r\n1,2\r\n3,4\r\n",
            b"h,a\n\n1,2\n\n\n3,4",
            b"h,a\n#c\n1,2\n# x,y\n3,4\n",
            b"h,a\r\n\r\n1,2\r\n#c\r\n3,4",
            b"h,a\n  \n1,2\n , \n3,4\n",
            b"h,a\n1,#2\n #3,4\n",
            b"h,a\r1,2\r3,4\r",
            b"h,a\n\r\n\r\r\n1,,2,\n#\n#",
            b"",
            b"\n\n",
            b"#only",
            b"a\n#x\r\ny\n",
            b",\n,,\n",
            b"x\n\r#c\n1\n",
        ];
        for c in cases {
            assert_eq!(
                kept(fast_records(c)),
                kept(csv_records(c)),
                "{:?}",
                String::from_utf8_lossy(c)
            );
        }
        // Random mixes of the bytes that matter.
        let mut state = 0x2545F4914F6CDD1Du64;
        let alphabet = b"ab1,.# \r\n\t";
        for _ in 0..20_000 {
            let data = random_bytes(&mut state, alphabet, 40);
            assert_eq!(
                kept(fast_records(&data)),
                kept(csv_records(&data)),
                "{:?}",
                String::from_utf8_lossy(&data)
            );
            // Each record's line is the one its first byte is on.
            let mut r = Records::new(&data, 0, 1);
            while let Some((line, a, _)) = r.next_range() {
                assert_eq!(line, 1 + memchr::memchr_iter(b'\n', &data[..a]).count());
            }
        }
    }
}
