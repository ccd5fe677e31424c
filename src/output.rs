//! Writers. Every file is written to a temporary name beside its target and renamed into place when complete,
//! so a failure never leaves a half-written output; the temporary file is removed on error.

use crate::error::{Error, Result};
use crate::geom::{self, Vec3};
use crate::pipeline::Detection;
use crate::take::{Format, Take};
use std::io::Write;
use std::path::Path;

/// Write `contents` to `path` atomically.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// The detect CSV contract: `frame,time,left,right,left_p,right_p`, one row per input frame in input order;
/// `frame` is the 0-based input row, `time` seconds from the first frame.
pub fn detection_csv(take: &Take, det: &Detection) -> String {
    let mut s = String::with_capacity(take.n_frames() * 40 + 64);
    s.push_str("frame,time,left,right,left_p,right_p\n");
    for f in 0..take.n_frames() {
        // Written digit by digit (`push_uint`, `push_fixed`): `write!` with `{:.6}` / `{:.4}` was a twentieth of
        // `detect`'s instructions on an 11,000-frame take, mostly its exact-decimal fallback (docs/benchmarks.md).
        push_uint(&mut s, f as u64);
        s.push(',');
        push_fixed(&mut s, take.times[f], 6);
        s.push(',');
        s.push(if det.labels[0][f] { '1' } else { '0' });
        s.push(',');
        s.push(if det.labels[1][f] { '1' } else { '0' });
        s.push(',');
        push_fixed(&mut s, det.probs[0][f], 4);
        s.push(',');
        push_fixed(&mut s, det.probs[1][f], 4);
        s.push('\n');
    }
    s
}

/// `detect --events`: `foot,event,frame,time`, one row per heel strike / toe off (see
/// [`crate::pipeline::gait_events`]).
pub fn events_csv(take: &Take, det: &Detection) -> String {
    let mut s = String::from("foot,event,frame,time\n");
    for e in crate::pipeline::gait_events(det, &take.times) {
        s.push_str(e.foot);
        s.push(',');
        s.push_str(e.event);
        s.push(',');
        push_uint(&mut s, e.frame as u64);
        s.push(',');
        push_fixed(&mut s, e.time, 6);
        s.push('\n');
    }
    s
}

fn push_uint(s: &mut String, mut v: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    // ASCII digits only.
    s.push_str(std::str::from_utf8(&buf[i..]).unwrap_or(""));
}

/// `write!(s, "{v:.digits$}")`: the exact binary value rounded to `digits` decimals, ties to even, as Rust's
/// formatter does, computed in integers for |v| < 2^52 and `digits` <= 9 (every time and probability `detect`
/// writes); anything else goes to the formatter itself. Test `fixed_point_matches_the_formatter`.
pub(crate) fn push_fixed(s: &mut String, v: f64, digits: u32) {
    use std::fmt::Write as _;
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    // v = m * 2^e exactly.
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if biased == 0x7ff || e >= 0 || digits > 9 {
        let _ = write!(s, "{v:.*}", digits as usize);
        return;
    }
    let k = (-e) as u32;
    let p10 = 10u128.pow(digits);
    // |v| * 10^digits = num / 2^k, num < 2^53 * 10^9 < 2^83.
    let num = m as u128 * p10;
    let q = if k >= 120 {
        0 // num / 2^k < 1/2
    } else {
        let q = num >> k;
        let rem = num - (q << k);
        let half = 1u128 << (k - 1);
        if rem > half || (rem == half && q & 1 == 1) {
            q + 1
        } else {
            q
        }
    };
    if bits >> 63 == 1 {
        s.push('-');
    }
    push_uint(s, (q / p10) as u64);
    if digits > 0 {
        s.push('.');
        let f = (q % p10) as u64;
        let mut buf = [b'0'; 9];
        let mut x = f;
        for i in (0..digits as usize).rev() {
            buf[i] = b'0' + (x % 10) as u8;
            x /= 10;
        }
        s.push_str(std::str::from_utf8(&buf[..digits as usize]).unwrap_or(""));
    }
}

/// Segments as JSON.
pub fn segments_json(take: &Take, det: &Detection) -> String {
    let v = serde_json::json!({
        "take": take.path.as_ref().map(|p| p.display().to_string()),
        "frames": take.n_frames(),
        "method": det.method.name(),
        "filter": det.filter.kind.name(),
        "min_plant_s": det.segment_settings.min_plant_s,
        "max_gap_s": det.segment_settings.max_gap_s,
        "left": det.segments[0],
        "right": det.segments[1],
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

fn fmt_num(v: f64) -> String {
    // Enough digits for millimetres in metres and for micrometres in millimetres; trailing zeros trimmed.
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Positions per frame (frame-major) written in the take's own layout. For a CSV input, the input's columns,
/// names and order with the joint coordinates replaced (in the file's units and axes; other columns, missing
/// joints and joints whose position equals the take's copied as they were). For other inputs, `frame,time,<Joint>X,<Joint>Y,<Joint>Z,...` in
/// metres, y up, empty cells for missing joints.
pub fn positions_csv(take: &Take, original: &[u8], positions: &[Vec3]) -> Result<String> {
    let nj = take.n_joints();
    if positions.len() != take.positions.len() {
        return Err(Error::InvalidArgument(format!(
            "{} positions for a take of {} frames x {nj} joints",
            positions.len(),
            take.n_frames()
        )));
    }
    if take.format == Format::Csv {
        // Streamed record by record with one reused record: collecting the file as a String per cell first
        // cost ~3 kB per frame of a Kinect v1 take (docs/reliability.md, long takes). Blank records and
        // `#` comments are skipped as by the reader, so the f-th data record is the take's frame f.
        // The file's own dialect (`take::csv::parse` notes a `;` or tab delimiter and a decimal comma).
        let delimiter = take
            .metadata
            .get("csv_delimiter")
            .and_then(|d| d.bytes().next())
            .unwrap_or(b',');
        let decimal_comma = take.metadata.get("csv_decimal").is_some_and(|d| d == ",");
        // UTF-16 text as the reader decoded it (the caller encodes the result back, `encoded_like`).
        let (original, _) = crate::take::encoding::to_utf8(original)?;
        let original = &*original;
        let mut rdr = crate::take::csv::reader_builder(delimiter).from_reader(original);
        let syntax = |e: ::csv::Error| {
            Error::format(
                crate::error::Location {
                    line: e.position().map(|p| p.line() as usize),
                    ..Default::default()
                },
                format!("CSV syntax: {e}"),
            )
        };
        let blank = |r: &::csv::ByteRecord| r.iter().all(|f| f.iter().all(u8::is_ascii_whitespace));
        let mut rec = ::csv::ByteRecord::new();
        // An Excel `sep=` line is given back as it was, before the header.
        let Some((_, sep)) =
            crate::take::csv::read_header(&mut rdr, original, delimiter, &mut rec)?
        else {
            return Err(Error::content(
                Default::default(),
                "empty file: no header and no frames",
            ));
        };
        let header: Vec<String> = rec
            .iter()
            .map(|f| String::from_utf8_lossy(f).into_owned())
            .collect();
        let (lay, ..) = crate::take::csv::layout(&header)?;
        // Line ends as the file's own (Windows spreadsheets write CRLF), so rows left alone stay byte-identical.
        let crlf =
            memchr::memchr(b'\n', original).is_some_and(|k| k > 0 && original[k - 1] == b'\r');
        let mut w = ::csv::WriterBuilder::new()
            .flexible(true)
            .delimiter(delimiter)
            .terminator(if crlf {
                ::csv::Terminator::CRLF
            } else {
                ::csv::Terminator::Any(b'\n')
            })
            .from_writer(Vec::with_capacity(original.len() + original.len() / 8));
        let io = |e: ::csv::Error| Error::InvalidArgument(format!("writing CSV: {e}"));
        if let Some(sep) = &sep {
            w.write_byte_record(sep).map_err(io)?;
        }
        w.write_byte_record(&::csv::ByteRecord::from(header.clone()))
            .map_err(io)?;
        let mut f = 0usize;
        let mut row: Vec<Vec<u8>> = Vec::new();
        while rdr.read_byte_record(&mut rec).map_err(syntax)? {
            if blank(&rec) {
                continue;
            }
            if f >= take.n_frames() {
                return Err(Error::InvalidArgument(format!(
                    "the CSV has more data rows than the take's {} frames",
                    take.n_frames()
                )));
            }
            row.clear();
            row.extend(rec.iter().map(<[u8]>::to_vec));
            for (j, cols) in lay.joint_columns.iter().enumerate() {
                let p = positions[f * nj + j];
                // A position equal to the input's keeps the input's own text (so rows a caller did not
                // change, such as frames far from any plant in `lock`, are byte-identical).
                let unchanged = p.map(f64::to_bits) == take.positions[f * nj + j].map(f64::to_bits);
                if geom::is_present(p)
                    && !unchanged
                    && take.tracking[f * nj + j] != crate::take::Tracking::Missing
                {
                    let q = take.to_file_space(p);
                    for k in 0..3 {
                        if let Some(cell) = row.get_mut(cols[k]) {
                            let mut t = fmt_num(q[k]);
                            if decimal_comma {
                                t = t.replacen('.', ",", 1);
                            }
                            *cell = t.into_bytes();
                        }
                    }
                }
            }
            w.write_record(&row).map_err(io)?;
            f += 1;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Error::InvalidArgument(format!("writing CSV: {e}")))?;
        // The reader checked only the cells it used; a column it ignored may hold other bytes, which are
        // refused rather than silently replaced.
        return String::from_utf8(bytes).map_err(|_| {
            Error::format(
                Default::default(),
                "not UTF-8 text in a column that is not a joint (is this a binary file?)",
            )
        });
    }
    Ok(named_csv(take, positions))
}

/// `text` (from [`positions_csv`]) as the bytes to write: in the take's own text encoding (a UTF-16 file is
/// given back as UTF-16, with its byte-order mark; `take::encoding`), else as it is.
pub fn encoded_like(take: &Take, text: &str) -> Vec<u8> {
    use crate::take::encoding::{self, Encoding};
    let enc = take
        .metadata
        .get("text_encoding")
        .and_then(|n| Encoding::from_name(n))
        .filter(|_| take.format == Format::Csv)
        .unwrap_or(Encoding::Utf8);
    encoding::encode(text, enc)
}

/// `frame,time,<Joint>X,<Joint>Y,<Joint>Z,...` in metres, y up, empty cells for missing joints: the layout
/// footplant writes for takes it made itself (`simulate`) or read from a non-CSV file. Read back by the CSV
/// reader.
pub fn named_csv(take: &Take, positions: &[Vec3]) -> String {
    use crate::take::Tracking;
    use std::fmt::Write as _;
    let nj = take.n_joints();
    // State columns only when the take has inferred or missing joints (Kinect v2 streams, simulated takes).
    let states = take.tracking.iter().any(|t| *t != Tracking::Tracked);
    let mut s = String::from("frame,time");
    for n in &take.joint_names {
        let n = n.replace([',', '"'], "_");
        let _ = write!(s, ",{n}X,{n}Y,{n}Z");
        if states {
            let _ = write!(s, ",{n}State");
        }
    }
    s.push('\n');
    for f in 0..take.n_frames() {
        let _ = write!(s, "{f},{:.6}", take.times[f]);
        for j in 0..nj {
            let p = positions[f * nj + j];
            let st = take.tracking[f * nj + j];
            if geom::is_present(p) && st != Tracking::Missing {
                let _ = write!(s, ",{},{},{}", fmt_num(p[0]), fmt_num(p[1]), fmt_num(p[2]));
            } else {
                s.push_str(",,,");
            }
            if states {
                let _ = write!(s, ",{}", st as u8);
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_matches_the_formatter() {
        let check = |v: f64, d: u32| {
            let mut a = String::new();
            push_fixed(&mut a, v, d);
            let b = format!("{v:.*}", d as usize);
            assert_eq!(a, b, "{v:e} with {d} decimals");
        };
        for v in [
            0.0,
            -0.0,
            0.25,
            0.125,
            0.5,
            1.5,
            2.5,
            0.375,
            -1e-5,
            5e-5,
            1.5e-4,
            0.01,
            0.99995,
            0.999949999,
            1.0,
            366.72,
            12.345,
            4503599627370495.5,
            4503599627370496.0,
            1e300,
            -1e300,
            5e-324,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            for d in [0, 1, 2, 4, 6, 9, 12] {
                check(v, d);
            }
        }
        let mut state = 0x243F6A8885A308D3u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..100_000 {
            let r = next();
            // Any bit pattern; times like a clock in ms / 1000; probabilities; exact ties m / 2^j.
            check(f64::from_bits(r), (r % 10) as u32);
            check((r % 100_000_000) as f64 / 1000.0, 6);
            check((r >> 11) as f64 / (1u64 << 53) as f64, 4);
            check(
                (r % 100_000) as f64 / (1u64 << (r % 20)) as f64,
                (r >> 60) as u32 % 7,
            );
        }
    }
}
