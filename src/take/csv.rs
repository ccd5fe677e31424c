//! CSV with named joint columns.
//!
//! Column names: `<Joint>X`, `<Joint>_x`, `<Joint>.x`, `<Joint> X` (any case), and UCalgary's
//! `Foot Left X, Y, Z` where the bare `Y` and `Z` continue the joint before them. Optional `<Joint>State` /
//! `<Joint>_state` columns (0/1/2 or NotTracked/Inferred/Tracked), a time column (`Timestamp` in ms, `time` in
//! s, `time_ms`, `time_s`), a floor plane (`FloorClipPlaneX..W`, `Floor_x..w`: Kinect's floor clip plane, one
//! per frame). Any other column is ignored, and so is a joint that lacks one of its three axes (UCalgary's
//! derived `HipDX`, `ShoulDX`).

use super::{Format, Plane, RawTake, Tracking};
use crate::error::{Error, Location, Result};
use crate::geom;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeUnit {
    Ms,
    S,
}

#[derive(Debug, Default)]
struct JointCols {
    name: String,
    xyz: [Option<usize>; 3],
    state: Option<usize>,
}

/// How the header maps onto joints; also used by writers that rewrite a CSV in its own layout.
#[derive(Debug)]
pub struct CsvLayout {
    pub header: Vec<String>,
    /// Per joint: the three coordinate column indices.
    pub joint_columns: Vec<[usize; 3]>,
    pub joint_names: Vec<String>,
    pub time_column: Option<usize>,
}

fn is_sep(c: char) -> bool {
    matches!(c, '_' | '.' | ' ' | '-' | ':')
}

/// Split `FootLeftX` / `Foot_Left_x` / `Foot Left.X` into ("FootLeft", 0); `Y` alone gives ("", 1).
fn split_axis(name: &str) -> Option<(String, usize)> {
    let t = name.trim();
    let last = t.chars().last()?;
    let axis = match last.to_ascii_lowercase() {
        'x' => 0,
        'y' => 1,
        'z' => 2,
        _ => return None,
    };
    let stem = t[..t.len() - 1].trim_end_matches(is_sep).trim();
    Some((stem.to_string(), axis))
}

fn split_suffix(name: &str, suffixes: &[&str]) -> Option<String> {
    let t = name.trim();
    let lower = t.to_ascii_lowercase();
    for s in suffixes {
        if lower.ends_with(s) && lower.len() > s.len() {
            let stem = t[..t.len() - s.len()].trim_end_matches(is_sep).trim();
            if !stem.is_empty() {
                return Some(stem.to_string());
            }
        }
    }
    None
}

fn time_unit(name: &str) -> Option<TimeUnit> {
    match crate::take::joints::normalize(name).as_str() {
        "timestamp" | "timems" | "timestampms" | "ms" => Some(TimeUnit::Ms),
        "time" | "times" | "timesec" | "seconds" | "t" => Some(TimeUnit::S),
        _ => None,
    }
}

fn is_floor(stem: &str) -> bool {
    matches!(
        crate::take::joints::normalize(stem).as_str(),
        "floor" | "floorclipplane" | "floorplane" | "floorclip"
    )
}

/// What the header says beyond the joints: floor plane columns (x, y, z, w), per-joint state columns, the
/// time unit.
pub type HeaderExtras = ([Option<usize>; 4], Vec<Option<usize>>, Option<TimeUnit>);

/// Read the header row into a layout.
pub fn layout(header: &[String]) -> Result<(CsvLayout, HeaderExtras)> {
    let mut joints: Vec<JointCols> = Vec::new();
    let mut time: Option<(usize, TimeUnit)> = None;
    let mut floor: [Option<usize>; 4] = [None; 4];
    let mut last_joint: Option<String> = None;
    for (i, raw) in header.iter().enumerate() {
        let name = raw.trim();
        if name.is_empty() {
            continue;
        }
        if time.is_none() {
            if let Some(u) = time_unit(name) {
                time = Some((i, u));
                continue;
            }
        }
        if let Some(stem) = split_suffix(name, &["trackingstate", "_state", ".state", "state"]) {
            let key = crate::take::joints::normalize(&stem);
            match joints
                .iter_mut()
                .find(|j| crate::take::joints::normalize(&j.name) == key)
            {
                Some(j) => j.state = Some(i),
                None => joints.push(JointCols {
                    name: stem,
                    state: Some(i),
                    ..Default::default()
                }),
            }
            continue;
        }
        // Kinect's floor clip plane has a W term as well as X/Y/Z.
        if let Some(stem) = split_suffix(name, &["w"]) {
            if is_floor(&stem) {
                floor[3] = Some(i);
                continue;
            }
        }
        if let Some((stem, axis)) = split_axis(name) {
            let stem = if stem.is_empty() {
                match &last_joint {
                    Some(j) => j.clone(),
                    None => continue,
                }
            } else {
                stem
            };
            if is_floor(&stem) {
                floor[axis] = Some(i);
                continue;
            }
            last_joint = Some(stem.clone());
            let key = crate::take::joints::normalize(&stem);
            if key.is_empty() {
                continue;
            }
            match joints
                .iter_mut()
                .find(|j| crate::take::joints::normalize(&j.name) == key)
            {
                Some(j) => {
                    if j.xyz[axis].is_none() {
                        j.xyz[axis] = Some(i);
                    }
                }
                None => {
                    let mut j = JointCols {
                        name: stem,
                        ..Default::default()
                    };
                    j.xyz[axis] = Some(i);
                    joints.push(j);
                }
            }
        }
    }
    let complete: Vec<&JointCols> = joints
        .iter()
        .filter(|j| j.xyz.iter().all(Option::is_some))
        .collect();
    let lay = CsvLayout {
        header: header.to_vec(),
        joint_columns: complete
            .iter()
            .map(|j| {
                [
                    j.xyz[0].unwrap_or(0),
                    j.xyz[1].unwrap_or(0),
                    j.xyz[2].unwrap_or(0),
                ]
            })
            .collect(),
        joint_names: complete.iter().map(|j| j.name.clone()).collect(),
        time_column: time.map(|t| t.0),
    };
    let states = complete.iter().map(|j| j.state).collect();
    Ok((lay, (floor, states, time.map(|t| t.1))))
}

fn parse_state(s: &str) -> Option<Tracking> {
    let t = s.trim();
    match t.to_ascii_lowercase().as_str() {
        "0" | "nottracked" | "not_tracked" | "missing" | "none" => Some(Tracking::Missing),
        "1" | "inferred" | "low" => Some(Tracking::Inferred),
        "2" | "tracked" | "high" | "medium" | "3" => Some(Tracking::Tracked),
        _ => t.parse::<f64>().ok().map(|v| match v as i64 {
            0 => Tracking::Missing,
            1 => Tracking::Inferred,
            _ => Tracking::Tracked,
        }),
    }
}

/// Parse a number cell. Empty and `nan` are missing (NaN); anything else that is not a number is an error.
pub fn parse_cell(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty() {
        return Some(f64::NAN);
    }
    t.parse::<f64>().ok()
}

fn syntax_error(e: ::csv::Error) -> Error {
    let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
    Error::format(
        Location {
            line: (line > 0).then_some(line),
            ..Default::default()
        },
        format!("CSV syntax: {e}"),
    )
}

/// Split CSV bytes into records with their 1-based line numbers; blank lines and `#` comments are skipped.
pub fn records(bytes: &[u8]) -> Result<Vec<(usize, Vec<String>)>> {
    let mut rdr = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let mut out = Vec::new();
    for rec in rdr.byte_records() {
        let rec = rec.map_err(syntax_error)?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        if rec.iter().all(|f| f.iter().all(u8::is_ascii_whitespace)) {
            continue;
        }
        let fields = rec
            .iter()
            .map(|f| {
                std::str::from_utf8(f).map(str::to_string).map_err(|_| {
                    Error::format(
                        Location::line(line),
                        "not UTF-8 text (is this a binary file?)",
                    )
                })
            })
            .collect::<Result<Vec<_>>>()?;
        out.push((line, fields));
    }
    Ok(out)
}

/// Number of meaningful header fields (a trailing comma gives an empty last name).
fn header_width(h: &[String]) -> usize {
    h.iter()
        .rposition(|s| !s.trim().is_empty())
        .map(|i| i + 1)
        .unwrap_or(0)
}

pub fn parse(bytes: &[u8]) -> Result<RawTake> {
    // Streamed with one reused record: a take has ~10^6 cells, and a String per cell was half of `detect`'s
    // time on an 11,000-frame take (docs/benchmark.md).
    let mut rdr = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let mut rec = ::csv::ByteRecord::new();
    let syntax = |e: ::csv::Error| {
        let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
        Error::format(
            Location {
                line: (line > 0).then_some(line),
                ..Default::default()
            },
            format!("CSV syntax: {e}"),
        )
    };
    let blank = |r: &::csv::ByteRecord| r.iter().all(|f| f.iter().all(u8::is_ascii_whitespace));
    let utf8 = |f: &[u8], line: usize| -> Result<String> {
        std::str::from_utf8(f).map(str::to_string).map_err(|_| {
            Error::format(
                Location::line(line),
                "not UTF-8 text (is this a binary file?)",
            )
        })
    };
    // Header: the first non-blank record.
    let mut header_rec = None;
    while rdr.read_byte_record(&mut rec).map_err(syntax)? {
        if !blank(&rec) {
            let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
            header_rec = Some((
                line,
                rec.iter()
                    .map(|f| utf8(f, line))
                    .collect::<Result<Vec<String>>>()?,
            ));
            break;
        }
    }
    let Some((hline, header)) = header_rec else {
        return Err(Error::content(
            Location::default(),
            "empty file: no header and no frames",
        ));
    };
    let hline = &hline;
    let header = &header;
    if header
        .iter()
        .all(|h| parse_cell(h).is_some_and(|v| v.is_finite()))
    {
        return Err(Error::format(
            Location::line(*hline),
            "the first row holds numbers, not column names; a CSV take needs a header such as Timestamp,FootLeftX,FootLeftY,FootLeftZ,...",
        ));
    }
    let (lay, (floor_cols, state_cols, tunit)) = layout(header)?;
    if lay.joint_names.is_empty() {
        return Err(Error::format(
            Location::line(*hline),
            "no joint coordinate columns in the header (expected names like FootLeftX, Foot_L_x or FootLeft.x)",
        ));
    }
    let nj = lay.joint_names.len();
    let mut raw = RawTake::new(Format::Csv, lay.joint_names.clone());
    let mut times = Vec::new();
    let mut floors: Vec<[f64; 4]> = Vec::new();
    let width = header_width(header);
    loop {
        if !rdr.read_byte_record(&mut rec).map_err(syntax)? {
            break;
        }
        if blank(&rec) {
            continue;
        }
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let used = rec
            .iter()
            .rposition(|f| !f.iter().all(u8::is_ascii_whitespace))
            .map(|i| i + 1)
            .unwrap_or(0);
        if used != width {
            return Err(Error::format(
                Location::line(line),
                format!("ragged row: {used} fields where the header has {width}"),
            ));
        }
        let cell = |c: usize| -> Result<&str> {
            std::str::from_utf8(rec.get(c).unwrap_or(b"")).map_err(|_| {
                Error::format(
                    Location::line(line),
                    "not UTF-8 text (is this a binary file?)",
                )
            })
        };
        let num = |c: usize| -> Result<f64> {
            let t = cell(c)?;
            parse_cell(t).ok_or_else(|| {
                Error::format(
                    Location::line(line).with_column(header[c].trim().to_string()),
                    format!("not a number: '{}'", crate::error::shown(t.trim())),
                )
            })
        };
        for (j, cols) in lay.joint_columns.iter().enumerate() {
            let p = [num(cols[0])?, num(cols[1])?, num(cols[2])?];
            raw.positions.push(p);
            let st = match state_cols[j] {
                Some(c) => parse_state(cell(c)?).ok_or_else(|| {
                    Error::format(
                        Location::line(line).with_column(header[c].trim().to_string()),
                        format!(
                            "not a tracking state: '{}' (use 0/1/2 or NotTracked/Inferred/Tracked)",
                            crate::error::shown(cell(c).unwrap_or("").trim())
                        ),
                    )
                })?,
                None => Tracking::Tracked,
            };
            raw.tracking.push(st);
        }
        if let (Some(c), Some(u)) = (lay.time_column, tunit) {
            let t = num(c)?;
            if !t.is_finite() {
                return Err(Error::BadValue {
                    at: Location::line(line).with_column(header[c].trim().to_string()),
                    message: "time is empty or not finite".into(),
                });
            }
            times.push(if u == TimeUnit::Ms { t / 1000.0 } else { t });
        }
        if floor_cols.iter().all(Option::is_some) {
            let v = [
                num(floor_cols[0].unwrap_or(0))?,
                num(floor_cols[1].unwrap_or(0))?,
                num(floor_cols[2].unwrap_or(0))?,
                num(floor_cols[3].unwrap_or(0))?,
            ];
            floors.push(v);
        }
        raw.lines.push(line);
    }
    debug_assert_eq!(raw.positions.len(), raw.lines.len() * nj);
    if raw.lines.is_empty() {
        return Err(Error::content(
            Location::line(*hline),
            "header only: the file has no frames",
        ));
    }
    if lay.time_column.is_some() {
        raw.times = Some(times);
    }
    // Kinect writes a zero plane while it has not found the floor; use the median of the real ones.
    let valid: Vec<[f64; 4]> = floors
        .into_iter()
        .filter(|f| f.iter().all(|v| v.is_finite()) && geom::norm([f[0], f[1], f[2]]) > 0.5)
        .collect();
    if !valid.is_empty() {
        let med = |k: usize| {
            let mut v: Vec<f64> = valid.iter().map(|f| f[k]).collect();
            geom::median(&mut v).unwrap_or(0.0)
        };
        let n = [med(0), med(1), med(2)];
        let len = geom::norm(n);
        raw.floor = Some(Plane {
            normal: geom::scale(n, 1.0 / len),
            d: med(3) / len,
        });
        raw.metadata.insert(
            "floor_source".into(),
            "file (floor clip plane columns)".into(),
        );
    }
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn header_styles() {
        let (lay, (_, states, t)) = layout(&h(&[
            "Timestamp",
            "FootLeftX",
            "FootLeftY",
            "FootLeftZ",
            "Foot_R_x",
            "Foot_R_y",
            "Foot_R_z",
            "Ankle.L.X",
            "Ankle.L.Y",
            "Ankle.L.Z",
            "Foot_R_state",
            "HipDX",
        ]))
        .unwrap();
        assert_eq!(lay.joint_names, vec!["FootLeft", "Foot_R", "Ankle.L"]);
        assert_eq!(lay.joint_columns[1], [4, 5, 6]);
        assert_eq!(states[1], Some(10));
        assert_eq!(t, Some(TimeUnit::Ms));
        assert_eq!(lay.time_column, Some(0));
    }

    #[test]
    fn ucalgary_continuation_columns() {
        let (lay, (_, _, t)) = layout(&h(&[
            "Foot Left X",
            " Y",
            " Z",
            " Ankle Left X",
            " Y",
            " Z ",
            "HipDX",
        ]))
        .unwrap();
        assert_eq!(lay.joint_names, vec!["Foot Left", "Ankle Left"]);
        assert_eq!(lay.joint_columns[1], [3, 4, 5]);
        assert_eq!(t, None);
    }

    #[test]
    fn rows_parse_and_errors_name_the_line() {
        let ok = b"time,AX,AY,AZ\n0,1,2,3\n0.5,,nan,1\n";
        let raw = parse(ok).unwrap();
        assert_eq!(raw.n_frames(), 2);
        assert_eq!(raw.times.as_deref(), Some(&[0.0, 0.5][..]));
        assert!(raw.positions[1][0].is_nan());
        let bad = b"time,AX,AY,AZ\n0,1,2,3\n0.5,1,abc,1\n";
        let e = parse(bad).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("AY") && e.contains("abc"),
            "{e}"
        );
        let ragged = b"time,AX,AY,AZ\n0,1,2\n";
        assert!(parse(ragged)
            .unwrap_err()
            .to_string()
            .contains("ragged row"));
        assert!(parse(b"time,AX,AY,AZ\n")
            .unwrap_err()
            .to_string()
            .contains("header only"));
        assert!(parse(b"").unwrap_err().to_string().contains("empty file"));
    }

    #[test]
    fn floor_clip_plane_columns() {
        let csv = b"FloorClipPlaneX,FloorClipPlaneY,FloorClipPlaneZ,FloorClipPlaneW,AX,AY,AZ\n0,0,0,0,1,1,1\n0,1,0,0.8,1,1,1\n0,1,0,0.8,1,1,1\n";
        let raw = parse(csv).unwrap();
        let f = raw.floor.unwrap();
        assert_eq!(f.normal, [0.0, 1.0, 0.0]);
        assert!((f.d - 0.8).abs() < 1e-12);
        assert_eq!(raw.joint_names, vec!["A"]);
    }
}
