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
        use std::fmt::Write as _;
        let _ = writeln!(
            s,
            "{},{:.6},{},{},{:.4},{:.4}",
            f,
            take.times[f],
            det.labels[0][f] as u8,
            det.labels[1][f] as u8,
            det.probs[0][f],
            det.probs[1][f]
        );
    }
    s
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
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .from_reader(original);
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
        let mut header: Option<Vec<String>> = None;
        while rdr.read_byte_record(&mut rec).map_err(syntax)? {
            if !blank(&rec) {
                header = Some(
                    rec.iter()
                        .map(|f| String::from_utf8_lossy(f).into_owned())
                        .collect(),
                );
                break;
            }
        }
        let header = header.ok_or_else(|| {
            Error::content(Default::default(), "empty file: no header and no frames")
        })?;
        let (lay, ..) = crate::take::csv::layout(&header)?;
        let mut w = ::csv::WriterBuilder::new()
            .flexible(true)
            .from_writer(Vec::with_capacity(original.len() + original.len() / 8));
        let io = |e: ::csv::Error| Error::InvalidArgument(format!("writing CSV: {e}"));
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
                            *cell = fmt_num(q[k]).into_bytes();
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
