//! CSV with named joint columns.
//!
//! Column names: `<Joint>X`, `<Joint>_x`, `<Joint>.x`, `<Joint> X` (any case), and UCalgary's
//! `Foot Left X, Y, Z` where the bare `Y` and `Z` continue the joint before them. Optional `<Joint>State` /
//! `<Joint>_state` columns (0/1/2 or NotTracked/Inferred/Tracked), a time column (`Timestamp` in ms, `time` in
//! s, `time_ms`, `time_s`), a floor plane (`FloorClipPlaneX..W`, `Floor_x..w`: Kinect's floor clip plane, one
//! per frame). Any other column is ignored, and so is a joint that lacks one of its three axes (UCalgary's
//! derived `HipDX`, `ShoulDX`).

use super::{fastnum, Format, Plane, RawTake, Tracking};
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
    parse_cell_in(s, b',')
}

/// [`parse_cell`] in a file separated by `delimiter`: where that is not a comma, one comma in a number is its
/// decimal separator (`0,25`, as spreadsheets in most European locales export), and a point still is one.
pub fn parse_cell_in(s: &str, delimiter: u8) -> Option<f64> {
    let t = s.trim();
    if t.is_empty() {
        return Some(f64::NAN);
    }
    if delimiter != b',' && t.contains(',') {
        return t.replacen(',', ".", 1).parse::<f64>().ok();
    }
    t.parse::<f64>().ok()
}

pub use super::fastnum::record_line;

/// The delimiters a CSV take may use.
const DELIMITERS: [u8; 3] = [b',', b';', b'\t'];

/// The delimiter an Excel `sep=` line names (`sep=;`, any case, the delimiter right after `=`, trailing spaces
/// allowed), or `None` when `line` is not one. Excel reads that first line as the file's delimiter instead of
/// the locale's, and exporters that target Excel write it; it is not a header.
fn sep_line(line: &[u8]) -> Option<u8> {
    let line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
    let end = line.len()
        - line
            .iter()
            .rev()
            .take_while(|b| matches!(b, b' ' | b'\r'))
            .count();
    let line = &line[..end];
    (line.len() == 5 && line[..4].eq_ignore_ascii_case(b"sep=")).then(|| line[4])
}

/// Whether `rec`, a file's first record read with `delimiter`, is an Excel `sep=` line: `Ok(true)` to skip it,
/// an error naming `line` when it names a delimiter footplant does not read.
pub fn skip_sep_record(rec: &::csv::ByteRecord, delimiter: u8, line: usize) -> Result<bool> {
    let joined = rec.iter().collect::<Vec<_>>().join(&delimiter);
    match sep_line(&joined) {
        None => Ok(false),
        Some(d) if d == delimiter => Ok(true),
        Some(d) => Err(Error::format(
            Location::line(line),
            format!(
                "the 'sep=' line names '{}' as the delimiter; footplant reads files separated by ',', ';' or tabs",
                (d as char).escape_default()
            ),
        )),
    }
}

/// The field delimiter of a CSV take: the one an Excel `sep=` first line names, else sniffed from the header
/// (the first line that is neither blank nor a `#` comment): the most frequent of `,`, `;` and tab outside
/// quotes, a comma on a tie or when there is none. Spreadsheets in locales with a decimal comma export
/// `;`-separated files, and many loggers write tabs; the header is the one line every take has and that holds no
/// numbers, so its separators are unambiguous.
pub fn sniff_delimiter(bytes: &[u8]) -> u8 {
    let mut rest = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let line = loop {
        let end = memchr::memchr2(b'\n', b'\r', rest).unwrap_or(rest.len());
        let line = &rest[..end];
        let t = line.trim_ascii_start();
        if !t.is_empty() && !t.starts_with(b"#") {
            break line;
        }
        if end >= rest.len() {
            return b',';
        }
        rest = &rest[end + 1..];
    };
    if let Some(d) = sep_line(line).filter(|d| DELIMITERS.contains(d)) {
        return d;
    }
    let (mut counts, mut quoted) = ([0usize; 3], false);
    for &c in line {
        match c {
            b'"' => quoted = !quoted,
            b',' if !quoted => counts[0] += 1,
            b';' if !quoted => counts[1] += 1,
            b'\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let best = (0..3)
        .max_by_key(|&k| (counts[k], std::cmp::Reverse(k)))
        .unwrap_or(0);
    if counts[best] == 0 {
        return b',';
    }
    DELIMITERS[best]
}

/// Reads the header of a CSV take into `rec`: the first record that is not blank, after an Excel `sep=` line.
/// Returns the header's line and the `sep=` record (for writers that give the file back), or `None` when the
/// file holds no record. `rdr` reads `bytes` with `delimiter`. Every reader of a take's header finds it here
/// ([`parse`], [`has_header_of_joints`], `output::positions_csv`).
pub fn read_header(
    rdr: &mut ::csv::Reader<&[u8]>,
    bytes: &[u8],
    delimiter: u8,
    rec: &mut ::csv::ByteRecord,
) -> Result<Option<(usize, Option<::csv::ByteRecord>)>> {
    let mut sep = None;
    while rdr.read_byte_record(rec).map_err(syntax_error)? {
        if rec.iter().all(|f| f.iter().all(u8::is_ascii_whitespace)) {
            continue;
        }
        let line = fastnum::record_line(bytes, rec.position());
        if sep.is_none() && skip_sep_record(rec, delimiter, line)? {
            sep = Some(rec.clone());
            continue;
        }
        return Ok(Some((line, sep)));
    }
    Ok(None)
}

/// Whether the bytes hold a table whose header names joint columns (a CSV take, whatever its extension). A file
/// whose `sep=` line names a delimiter the reader does not split on counts as one, so the reader names the line.
pub fn has_header_of_joints(bytes: &[u8]) -> bool {
    let delimiter = sniff_delimiter(bytes);
    let mut rdr = reader_builder(delimiter).from_reader(bytes);
    let mut rec = ::csv::ByteRecord::new();
    match read_header(&mut rdr, bytes, delimiter, &mut rec) {
        Ok(Some(_)) => {
            let header: Vec<String> = rec
                .iter()
                .map(|f| String::from_utf8_lossy(f).into_owned())
                .collect();
            layout(&header).is_ok_and(|(lay, _)| !lay.joint_names.is_empty())
        }
        Ok(None) => false,
        Err(_) => true,
    }
}

/// The csv crate's reader configured as every CSV reader here uses it, for a file separated by `delimiter`.
pub fn reader_builder(delimiter: u8) -> ::csv::ReaderBuilder {
    let mut b = ::csv::ReaderBuilder::new();
    b.has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .delimiter(delimiter);
    b
}

fn syntax_error(e: ::csv::Error) -> Error {
    let line = e.position().map_or(0, |p| p.line() as usize);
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
    let delimiter = sniff_delimiter(bytes);
    let mut rdr = reader_builder(delimiter).from_reader(bytes);
    let mut out = Vec::new();
    for rec in rdr.byte_records() {
        let rec = rec.map_err(syntax_error)?;
        let line = fastnum::record_line(bytes, rec.position());
        if rec.iter().all(|f| f.iter().all(u8::is_ascii_whitespace)) {
            continue;
        }
        if out.is_empty() && skip_sep_record(&rec, delimiter, line)? {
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

/// The columns a data row is read from.
struct RowColumns<'a> {
    header: &'a [String],
    lay: &'a CsvLayout,
    state_cols: &'a [Option<usize>],
    floor_cols: Option<[Option<usize>; 4]>,
    time: Option<(usize, TimeUnit)>,
    width: usize,
    /// The field delimiter (`sniff_delimiter`).
    delimiter: u8,
}

/// What the data rows give, in file order.
#[derive(Default)]
struct RowOut {
    positions: Vec<geom::Vec3>,
    tracking: Vec<Tracking>,
    lines: Vec<usize>,
    times: Vec<f64>,
    floors: Vec<[f64; 4]>,
}

impl RowOut {
    fn with_capacity(rows: usize, nj: usize, timed: bool) -> RowOut {
        RowOut {
            positions: Vec::with_capacity(rows * nj),
            tracking: Vec::with_capacity(rows * nj),
            lines: Vec::with_capacity(rows),
            times: Vec::with_capacity(if timed { rows } else { 0 }),
            floors: Vec::new(),
        }
    }
    fn append(&mut self, mut o: RowOut) {
        self.positions.append(&mut o.positions);
        self.tracking.append(&mut o.tracking);
        self.lines.append(&mut o.lines);
        self.times.append(&mut o.times);
        self.floors.append(&mut o.floors);
    }
}

/// One data row, however it was split (`get(c)`: field c's bytes, None past the end): blank rows are skipped,
/// ragged ones refused, the joint, state, time and floor cells parsed in that order (the first bad one is the
/// error reported).
fn push_row<'r>(
    cols: &RowColumns,
    n_fields: usize,
    get: impl Fn(usize) -> Option<&'r [u8]>,
    line: usize,
    out: &mut RowOut,
) -> Result<()> {
    let ws = |c: usize| get(c).unwrap_or(b"").iter().all(u8::is_ascii_whitespace);
    // Fields up to the last one that is not blank (a trailing comma gives an empty last field).
    let used = (0..n_fields)
        .rposition(|c| !ws(c))
        .map(|i| i + 1)
        .unwrap_or(0);
    if used == 0 {
        return Ok(());
    }
    if used != cols.width {
        return Err(Error::format(
            Location::line(line),
            format!(
                "ragged row: {used} fields where the header has {}",
                cols.width
            ),
        ));
    }
    let header = cols.header;
    let cell = |c: usize| -> Result<&str> {
        std::str::from_utf8(get(c).unwrap_or(b"")).map_err(|_| {
            Error::format(
                Location::line(line),
                "not UTF-8 text (is this a binary file?)",
            )
        })
    };
    let num = |c: usize| -> Result<f64> {
        // Plain decimals straight from the bytes; anything else (and every error) through parse_cell.
        let b = get(c).unwrap_or(b"");
        let fast = match cols.delimiter {
            b',' => fastnum::parse_f64(b),
            b';' => fastnum::parse_f64_in::<b';'>(b),
            _ => fastnum::parse_f64_in::<b'\t'>(b),
        };
        if let Some(v) = fast {
            return Ok(v);
        }
        let t = cell(c)?;
        parse_cell_in(t, cols.delimiter).ok_or_else(|| {
            // A quoted `"0,25"` in a comma-separated file (pandas' `to_csv(decimal=",")`, spreadsheets in a
            // decimal-comma locale told to separate by commas): the comma is a decimal comma or a thousands
            // separator (`"1,234"` mm), and the file does not say which, so it is not guessed.
            let hint = if cols.delimiter == b',' && parse_cell_in(t, b';').is_some() {
                " (a comma inside a number in a comma-separated file: save it with ';' or tabs between the \
                 fields if the comma is a decimal comma, or without thousands separators)"
            } else {
                ""
            };
            Error::format(
                Location::line(line).with_column(header[c].trim().to_string()),
                format!("not a number: '{}'{hint}", crate::error::shown(t.trim())),
            )
        })
    };
    for (j, xyz) in cols.lay.joint_columns.iter().enumerate() {
        let p = [num(xyz[0])?, num(xyz[1])?, num(xyz[2])?];
        out.positions.push(p);
        let st = match cols.state_cols[j] {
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
        out.tracking.push(st);
    }
    if let Some((c, u)) = cols.time {
        let t = num(c)?;
        if !t.is_finite() {
            return Err(Error::BadValue {
                at: Location::line(line).with_column(header[c].trim().to_string()),
                message: "time is empty or not finite".into(),
            });
        }
        out.times
            .push(if u == TimeUnit::Ms { t / 1000.0 } else { t });
    }
    if let Some(f) = cols.floor_cols {
        let v = [
            num(f[0].unwrap_or(0))?,
            num(f[1].unwrap_or(0))?,
            num(f[2].unwrap_or(0))?,
            num(f[3].unwrap_or(0))?,
        ];
        out.floors.push(v);
    }
    out.lines.push(line);
    Ok(())
}

/// Data rows from which a file is read on two threads (about 1 MB of a 20-joint Kinect CSV; below that a
/// thread costs more than it saves).
const PARALLEL_ROWS: usize = 2000;

/// Where `fastnum::read_row` puts each column's number: joints' x, y, z in slots 0..3 nj, then the state
/// columns (one per joint that has one, in joint order), the time, the four floor-plane values. None when
/// two uses share a column (not a layout `layout` builds, but then only the general code is used).
struct FastPlan {
    slot_of: Option<Vec<Option<u32>>>,
    slots: usize,
}

impl FastPlan {
    fn new(cols: &RowColumns, nj: usize, width: usize) -> FastPlan {
        let mut slot_of: Vec<Option<u32>> = vec![None; width];
        let mut next = 0u32;
        let mut ok = true;
        let mut put = |c: usize, slot_of: &mut Vec<Option<u32>>| {
            match slot_of.get_mut(c) {
                Some(s @ None) => *s = Some(next),
                _ => ok = false,
            }
            next += 1;
        };
        for xyz in &cols.lay.joint_columns {
            for &c in xyz {
                put(c, &mut slot_of);
            }
        }
        for c in cols.state_cols.iter().flatten() {
            put(*c, &mut slot_of);
        }
        if let Some((c, _)) = cols.time {
            put(c, &mut slot_of);
        }
        if let Some(f) = cols.floor_cols {
            for c in f.iter().flatten() {
                put(*c, &mut slot_of);
            }
        }
        debug_assert!(next as usize >= 3 * nj);
        FastPlan {
            slots: next as usize,
            slot_of: ok.then_some(slot_of),
        }
    }
}

/// The values `fastnum::read_row` read, pushed as push_row pushes them. False (nothing pushed) where push_row
/// would see something to refuse: an empty state or time cell; the caller then runs push_row on the row.
fn push_fast(cols: &RowColumns, vals: &[f64], nj: usize, line: usize, out: &mut RowOut) -> bool {
    let mut k = 3 * nj;
    let states = k;
    for _ in cols.state_cols.iter().flatten() {
        if vals[k].is_nan() {
            return false;
        }
        k += 1;
    }
    let time = cols.time.map(|(_, u)| {
        let t = vals[k];
        k += 1;
        (t, u)
    });
    if time.is_some_and(|(t, _)| !t.is_finite()) {
        return false;
    }
    let mut s = states;
    for (j, xyz) in vals[..3 * nj].chunks_exact(3).enumerate() {
        out.positions.push([xyz[0], xyz[1], xyz[2]]);
        out.tracking.push(match cols.state_cols[j] {
            // parse_state of a number: 0 missing, 1 inferred, anything else tracked.
            Some(_) => {
                let v = vals[s];
                s += 1;
                match v as i64 {
                    0 => Tracking::Missing,
                    1 => Tracking::Inferred,
                    _ => Tracking::Tracked,
                }
            }
            None => Tracking::Tracked,
        });
    }
    if let Some((t, u)) = time {
        out.times
            .push(if u == TimeUnit::Ms { t / 1000.0 } else { t });
    }
    if cols.floor_cols.is_some() {
        out.floors
            .push([vals[k], vals[k + 1], vals[k + 2], vals[k + 3]]);
    }
    out.lines.push(line);
    true
}

pub fn parse(bytes: &[u8]) -> Result<RawTake> {
    parse_rows(bytes, true)
}

/// `fast`: split unquoted rows with `fastnum::Records` (false only in tests, which check both give the same).
fn parse_rows(bytes: &[u8], fast: bool) -> Result<RawTake> {
    // The header through the csv crate; the rows through `fastnum::Records` when the file has no quotes (else
    // the crate, with one reused record): a take has ~10^6 cells, and the crate's state machine and `str`
    // parsing were a third of `detect`'s instructions on an 11,000-frame take (docs/benchmarks.md).
    let delimiter = sniff_delimiter(bytes);
    let mut rdr = reader_builder(delimiter).from_reader(bytes);
    let mut rec = ::csv::ByteRecord::new();
    let syntax = syntax_error;
    let utf8 = |f: &[u8], line: usize| -> Result<String> {
        std::str::from_utf8(f).map(str::to_string).map_err(|_| {
            Error::format(
                Location::line(line),
                "not UTF-8 text (is this a binary file?)",
            )
        })
    };
    let Some((hline, _)) = read_header(&mut rdr, bytes, delimiter, &mut rec)? else {
        return Err(Error::content(
            Location::default(),
            "empty file: no header and no frames",
        ));
    };
    let header = rec
        .iter()
        .map(|f| utf8(f, hline))
        .collect::<Result<Vec<String>>>()?;
    let hline = &hline;
    let header = &header;
    if header
        .iter()
        .all(|h| parse_cell_in(h, delimiter).is_some_and(|v| v.is_finite()))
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
    let width = header_width(header);
    let cols = RowColumns {
        header,
        lay: &lay,
        state_cols: &state_cols,
        floor_cols: floor_cols.iter().all(Option::is_some).then_some(floor_cols),
        time: lay.time_column.zip(tunit),
        width,
        delimiter,
    };
    // The rest of the file after the header: reserve for every line it could hold (growing the vectors was a
    // tenth of the reader's instructions, docs/benchmarks.md). Every data row has `width` fields, so at least
    // width - 1 commas and a terminator: the bound keeps a file of bare newlines from reserving more than a
    // few times its own size.
    let rest_at = (rdr.position().byte() as usize).min(bytes.len());
    let rest = &bytes[rest_at..];
    let rows = (memchr::memchr_iter(b'\n', rest).count() + 1).min(rest.len() / width.max(1) + 1);
    let timed = cols.time.is_some();
    let mut out = RowOut::with_capacity(rows, nj, timed);
    if fast && memchr::memchr(b'"', rest).is_none() {
        // No quotes: the records are split directly, as the csv crate would split them (fastnum::Records), and
        // a row whose cells are all plain decimals is read in one pass over its bytes (fastnum::read_row);
        // any other row goes through push_row, the general code, with its checks and messages.
        let plan = FastPlan::new(&cols, nj, width);
        let mut recs = fastnum::Records::new(bytes, rest_at, rdr.position().line() as usize);
        let mut ranges: Vec<(usize, usize, usize)> = Vec::with_capacity(rows);
        while let Some(r) = recs.next_range() {
            ranges.push(r);
        }
        let read = |ranges: &[(usize, usize, usize)], out: &mut RowOut| -> Result<()> {
            let mut vals = vec![0.0; plan.slots];
            let mut bounds: Vec<(usize, usize)> = Vec::with_capacity(width + 4);
            for &(line, a, b) in ranges {
                if let Some(plan) = &plan.slot_of {
                    let read = match delimiter {
                        b',' => fastnum::read_row::<b','>(bytes, a, b, plan, width, &mut vals),
                        b';' => fastnum::read_row::<b';'>(bytes, a, b, plan, width, &mut vals),
                        _ => fastnum::read_row::<b'\t'>(bytes, a, b, plan, width, &mut vals),
                    };
                    if read && push_fast(&cols, &vals, nj, line, out) {
                        continue;
                    }
                }
                let rec = &bytes[a..b];
                bounds.clear();
                let mut start = 0;
                for k in memchr::memchr_iter(delimiter, rec) {
                    bounds.push((start, k));
                    start = k + 1;
                }
                bounds.push((start, rec.len()));
                let get = |c: usize| bounds.get(c).map(|&(a, b)| &rec[a..b]);
                push_row(&cols, bounds.len(), get, line, out)?;
            }
            Ok(())
        };
        // Rows are independent: a long file's second half is read on a second thread, into its own vectors
        // appended after the first half's. The first error in file order is the one reported, as when reading
        // in one go (the first half's if it has one).
        if ranges.len() >= PARALLEL_ROWS && crate::par::parallel() {
            let (first, second) = ranges.split_at(ranges.len() / 2);
            let (a, b) = std::thread::scope(|sc| {
                let h = sc.spawn(|| {
                    let mut o = RowOut::with_capacity(second.len(), nj, timed);
                    read(second, &mut o).map(|_| o)
                });
                let a = read(first, &mut out);
                (a, h.join())
            });
            a?;
            // A panic on the helper would be a bug; read its half here instead.
            let rest = match b {
                Ok(r) => r?,
                Err(_) => {
                    let mut o = RowOut::with_capacity(second.len(), nj, timed);
                    read(second, &mut o)?;
                    o
                }
            };
            out.append(rest);
        } else {
            read(&ranges, &mut out)?;
        }
    } else {
        loop {
            if !rdr.read_byte_record(&mut rec).map_err(syntax)? {
                break;
            }
            let line = fastnum::record_line(bytes, rec.position());
            push_row(&cols, rec.len(), |c| rec.get(c), line, &mut out)?;
        }
    }
    let RowOut {
        positions,
        tracking,
        lines,
        times,
        floors,
    } = out;
    raw.positions = positions;
    raw.tracking = tracking;
    raw.lines = lines;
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
    // Writers that give the file back in its own layout (`output::positions_csv`) write the same dialect.
    if delimiter != b',' {
        raw.metadata
            .insert("csv_delimiter".into(), (delimiter as char).to_string());
        // The first data row: the reader stops after the header's `\r` in a CRLF file (Windows spreadsheets
        // write CRLF), so blank and comment lines are skipped, not only the rest of the header's line.
        let first = bytes[rest_at..]
            .split(|b| *b == b'\n')
            .map(<[u8]>::trim_ascii)
            .find(|l| !l.is_empty() && !l.starts_with(b"#"))
            .unwrap_or_default();
        if memchr::memchr(b',', first).is_some() {
            raw.metadata.insert("csv_decimal".into(), ",".into());
        }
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
mod tests;
