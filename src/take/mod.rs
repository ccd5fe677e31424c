//! Takes: reading every supported layout into one canonical form.
//!
//! Canonical form: positions in metres in a right-handed frame with +y up (Kinect camera convention: x to the
//! sensor's left, y up, z away from the sensor), NaN where a joint is missing, a tracking state per joint and
//! frame, frame times in seconds, the file's joint names, and which joint plays which [`Role`].
//!
//! Readers (`csv`, `text`, `bvh`, `azure`) parse bytes into a [`RawTake`] in the file's own units and axes;
//! [`RawTake::finish`] then detects units and the up axis from the skeleton (overridable), marks missing data,
//! validates, and maps roles. Keeping the file's transform lets writers go back to the file's own space.

pub mod azure;
pub mod bodies;
pub mod bvh;
pub mod c3d;
pub mod csv;
pub mod encoding;
mod fastnum;
mod finish;
pub mod joints;
pub mod kinect_v2_csv;
pub mod msr_action3d;
pub mod msrc12;
pub mod ntu;
pub mod plausible;
pub mod text;

use crate::error::{Error, Location, Result};
use crate::geom::{self, Vec3};
pub use joints::{Role, RoleMap, Skeleton};
pub use plausible::{Break, BreakKind, Glitches};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Per joint and frame. The numbers are Kinect v2's TrackingState codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Tracking {
    Missing = 0,
    Inferred = 1,
    Tracked = 2,
}

/// The file layouts we read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// CSV with named joint columns (Kinder-Gator, UCalgary, our own outputs, most exporters).
    Csv,
    /// Whitespace text: frame id then 20 Kinect v1 joints x (x y z) (UTKinect-Action3D).
    UtKinect,
    /// Whitespace text: frame, time in ms, 25 Kinect v2 joints x (state x y z qx qy qz qw).
    KinectV2Stream,
    /// Biovision hierarchy with forward kinematics.
    Bvh,
    /// Azure Kinect Body Tracking SDK offline-processor JSON.
    AzureJson,
    /// NTU RGB+D / NTU 120 `.skeleton` text: counts, body info lines, 25 Kinect v2 joints x 12 values.
    NtuSkeleton,
    /// MSR Action3D `*_skeleton3D.txt`: 20 lines of `x y z confidence` a frame.
    MsrAction3d,
    /// MSRC-12 `.csv` (space-separated): time in µs + 20 Kinect v1 joints x (x y z state).
    Msrc12,
    /// Microsoft KinectReader CSV without header: 100 ns ticks + 25 Kinect v2 joints x (x y z state).
    KinectV2Csv,
    /// C3D optical markers (Plug-in-Gait and similar), mapped to joints by `take::c3d`.
    C3d,
    /// Positions handed over in memory (the Python API, Blender armatures); never sniffed from a file.
    Array,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::UtKinect => "utkinect",
            Format::KinectV2Stream => "kinect-v2-stream",
            Format::Bvh => "bvh",
            Format::AzureJson => "azure-json",
            Format::NtuSkeleton => "ntu-skeleton",
            Format::MsrAction3d => "msr-action3d",
            Format::Msrc12 => "msrc12",
            Format::KinectV2Csv => "kinect-v2-csv",
            Format::C3d => "c3d",
            Format::Array => "array",
        }
    }
    /// Every layout read from files, in the order of `--format`'s list.
    pub const FILE_FORMATS: [Format; 10] = [
        Format::Csv,
        Format::UtKinect,
        Format::KinectV2Stream,
        Format::Bvh,
        Format::AzureJson,
        Format::NtuSkeleton,
        Format::MsrAction3d,
        Format::Msrc12,
        Format::KinectV2Csv,
        Format::C3d,
    ];
    pub fn from_name(s: &str) -> Option<Format> {
        Format::FILE_FORMATS.into_iter().find(|f| f.name() == s)
    }
}

/// Length units a file may be written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Units {
    M,
    Cm,
    Mm,
    Inch,
    /// CMU's BVH unit: 1/0.45 inch (x 0.05644 = metres).
    Cmu,
}

impl Units {
    pub fn metres(self) -> f64 {
        match self {
            Units::M => 1.0,
            Units::Cm => 0.01,
            Units::Mm => 0.001,
            Units::Inch => 0.0254,
            Units::Cmu => 0.0254 / 0.45,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Units::M => "m",
            Units::Cm => "cm",
            Units::Mm => "mm",
            Units::Inch => "in",
            Units::Cmu => "cmu",
        }
    }
    pub fn from_name(s: &str) -> Option<Units> {
        [Units::M, Units::Cm, Units::Mm, Units::Inch, Units::Cmu]
            .into_iter()
            .find(|u| u.name() == s)
    }
}

/// The file's up axis, signed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    #[serde(rename = "+x")]
    PosX,
    #[serde(rename = "-x")]
    NegX,
    #[serde(rename = "+y")]
    PosY,
    #[serde(rename = "-y")]
    NegY,
    #[serde(rename = "+z")]
    PosZ,
    #[serde(rename = "-z")]
    NegZ,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::PosX => "+x",
            Axis::NegX => "-x",
            Axis::PosY => "+y",
            Axis::NegY => "-y",
            Axis::PosZ => "+z",
            Axis::NegZ => "-z",
        }
    }
    pub fn from_name(s: &str) -> Option<Axis> {
        match s {
            "x" | "+x" => Some(Axis::PosX),
            "-x" => Some(Axis::NegX),
            "y" | "+y" => Some(Axis::PosY),
            "-y" => Some(Axis::NegY),
            "z" | "+z" => Some(Axis::PosZ),
            "-z" => Some(Axis::NegZ),
            _ => None,
        }
    }
    /// A proper rotation (signed permutation, det +1) taking this axis to +y.
    pub fn to_y_up(self) -> [[f64; 3]; 3] {
        match self {
            Axis::PosY => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            // Azure camera space (y down, z forward): turn half a turn about z, which also makes x point to
            // the sensor's left as in Kinect v1/v2.
            Axis::NegY => [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
            Axis::PosZ => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
            Axis::NegZ => [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
            Axis::PosX => [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            Axis::NegX => [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }
}

/// A plane n.p + d = 0 with |n| = 1 and n pointing up; the signed height of p is n.p + d.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    pub normal: Vec3,
    pub d: f64,
}

impl Plane {
    pub fn height(&self, p: Vec3) -> f64 {
        geom::dot(self.normal, p) + self.d
    }
}

/// How a take's clock was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSource {
    /// Times read from the file (timestamps, BVH frame time).
    File,
    /// Frame ids from the file divided by a frame rate (UTKinect).
    FrameIds { fps: f64 },
    /// Row index divided by a frame rate (no clock in the file, or `--fps` given).
    Fps { fps: f64 },
}

/// What a reader produces: the file's own units and axes, nothing validated beyond syntax.
#[derive(Clone, Debug)]
pub struct RawTake {
    pub format: Format,
    pub joint_names: Vec<String>,
    /// Frame times in seconds when the file has a clock.
    pub times: Option<Vec<f64>>,
    /// Frame ids (UTKinect) to be divided by a frame rate.
    pub frame_ids: Option<Vec<f64>>,
    /// Frame-major, `n_frames * n_joints`, file units and axes. NaN for absent values.
    pub positions: Vec<Vec3>,
    /// Tracking state from the file where it has one (else all `Tracked`; (0,0,0) and NaN become Missing later).
    pub tracking: Vec<Tracking>,
    /// 1-based source line of each frame (for error messages); 0 when the format has no lines.
    pub lines: Vec<usize>,
    /// A floor plane from the file (file units and axes), e.g. Kinect's FloorClipPlane.
    pub floor: Option<Plane>,
    /// Units the format prescribes (Azure: mm). Detection still runs; this breaks ties.
    pub units_hint: Option<Units>,
    /// Units the detector may choose among.
    pub units_allowed: Vec<Units>,
    pub metadata: BTreeMap<String, String>,
    /// Extra frame rate information (BVH frame time) for TimeSource reporting.
    pub native_fps: Option<f64>,
    /// Parent joint of each joint where the file has a hierarchy (BVH), `None` for roots.
    pub parents: Option<Vec<Option<usize>>>,
}

impl RawTake {
    pub fn new(format: Format, joint_names: Vec<String>) -> Self {
        RawTake {
            format,
            joint_names,
            times: None,
            frame_ids: None,
            positions: Vec::new(),
            tracking: Vec::new(),
            lines: Vec::new(),
            floor: None,
            units_hint: None,
            units_allowed: vec![Units::M, Units::Cm, Units::Mm],
            metadata: BTreeMap::new(),
            native_fps: None,
            parents: None,
        }
    }
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }
    pub fn n_frames(&self) -> usize {
        self.positions
            .len()
            .checked_div(self.n_joints())
            .unwrap_or(0)
    }
}

/// Options that change how a file is read.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    pub format: Option<Format>,
    pub units: Option<Units>,
    pub up: Option<Axis>,
    /// Frame rate for files without a clock (default 30) or to override the file's clock.
    pub fps: Option<f64>,
    pub preset: Option<Skeleton>,
    pub joint_map: Option<BTreeMap<String, String>>,
    /// The body to follow in files with several (NTU, Azure; default: the body seen most, see [`bodies`]).
    pub body: Option<u64>,
}

/// A canonical take. See the module docs for the conventions.
#[derive(Clone, Debug)]
pub struct Take {
    pub path: Option<PathBuf>,
    pub format: Format,
    pub skeleton: Skeleton,
    pub joint_names: Vec<String>,
    pub roles: RoleMap,
    /// Seconds, non-decreasing (equal times are allowed: UTKinect repeats frame ids).
    pub times: Vec<f64>,
    pub time_source: TimeSource,
    /// Frame-major `n_frames * n_joints`, metres, +y up. NaN where missing.
    pub positions: Vec<Vec3>,
    pub tracking: Vec<Tracking>,
    /// 1-based source line per frame, 0 when not applicable.
    pub lines: Vec<usize>,
    pub units: Units,
    pub up: Axis,
    /// Floor plane from the file, canonical space.
    pub floor: Option<Plane>,
    pub metadata: BTreeMap<String, String>,
    /// The file's joint hierarchy (BVH): parent joint index per joint, `None` for roots; `None` for formats
    /// without one (the rig then uses the sensor's standard tree, see `rig`).
    pub parents: Option<Vec<Option<usize>>>,
    /// Implausible frames and joints masked while reading, and the track breaks that cut the take into
    /// stretches (`plausible`); empty for a clean take.
    pub glitches: Glitches,
}

/// Default frame rate for files without a clock (Kinect v1 and v2 both stream at 30 Hz).
pub const DEFAULT_FPS: f64 = 30.0;
/// A coordinate beyond this (metres, after unit conversion) is a corrupt value, not a body.
pub const MAX_ABS_COORD_M: f64 = 1000.0;

/// Joint positions a reader may produce per byte of input, beyond a fixed allowance. Real layouts make well
/// under one per byte (a CSV cell or BVH value is several bytes, a Kinect v2 line of 202 numbers gives 25), but
/// a few formats can repeat many joints for almost no bytes: BVH joints without channels (a 2-byte frame line
/// then yields every joint), Azure frames without the body, Kinect v2 lines without one. This keeps the memory
/// of a read proportional to the file (24 bytes a position, so at most ~400 bytes per input byte) instead of
/// letting a small corrupt file ask for gigabytes.
pub const MAX_POSITIONS_PER_BYTE: usize = 16;
const POSITIONS_ALLOWANCE: usize = 1 << 20;

/// Refuse to go on reading when `positions` exceed what `input_len` bytes may produce.
pub(crate) fn check_positions(
    positions: usize,
    input_len: usize,
    at: Location,
    joints: usize,
) -> Result<()> {
    let limit = input_len
        .saturating_mul(MAX_POSITIONS_PER_BYTE)
        .saturating_add(POSITIONS_ALLOWANCE);
    if positions > limit {
        return Err(Error::format(
            at,
            format!(
                "{joints} joints a frame pass {limit} positions from a {input_len}-byte file (over {MAX_POSITIONS_PER_BYTE} a byte); is the skeleton corrupt?"
            ),
        ));
    }
    Ok(())
}

impl Take {
    pub fn n_frames(&self) -> usize {
        self.times.len()
    }
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }
    pub fn pos(&self, frame: usize, joint: usize) -> Vec3 {
        self.positions[frame * self.n_joints() + joint]
    }
    pub fn state(&self, frame: usize, joint: usize) -> Tracking {
        self.tracking[frame * self.n_joints() + joint]
    }
    /// The joint playing `role`; every role in [`Role::REQUIRED`] and the pelvis exist after `finish`.
    pub fn joint(&self, role: Role) -> Option<usize> {
        self.roles.get(role)
    }
    pub fn name(&self) -> String {
        self.path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "<take>".into())
    }
    /// Canonical -> file space (units and axes), for writers that give back the file's own layout.
    pub fn to_file_space(&self, p: Vec3) -> Vec3 {
        let r = self.up.to_y_up();
        // r is orthogonal: the inverse is its transpose.
        let s = 1.0 / self.units.metres();
        [
            (r[0][0] * p[0] + r[1][0] * p[1] + r[2][0] * p[2]) * s,
            (r[0][1] * p[0] + r[1][1] * p[1] + r[2][1] * p[2]) * s,
            (r[0][2] * p[0] + r[1][2] * p[1] + r[2][2] * p[2]) * s,
        ]
    }
    /// Frames `r` as a take of their own (times, lines and file space unchanged, no breaks): what
    /// `pipeline` runs each stretch between track breaks on.
    pub fn frames(&self, r: std::ops::Range<usize>) -> Take {
        let nj = self.n_joints();
        Take {
            path: self.path.clone(),
            format: self.format,
            skeleton: self.skeleton,
            joint_names: self.joint_names.clone(),
            roles: self.roles.clone(),
            times: self.times[r.clone()].to_vec(),
            time_source: self.time_source,
            positions: self.positions[r.start * nj..r.end * nj].to_vec(),
            tracking: self.tracking[r.start * nj..r.end * nj].to_vec(),
            // Takes from arrays have no source lines (empty), so the range may not exist.
            lines: self
                .lines
                .get(r.clone())
                .map(<[usize]>::to_vec)
                .unwrap_or_default(),
            units: self.units,
            up: self.up,
            floor: self.floor,
            metadata: self.metadata.clone(),
            parents: self.parents.clone(),
            glitches: Glitches::default(),
        }
    }
    /// Median frame step over distinct times, in seconds.
    pub fn median_dt(&self) -> f64 {
        let mut d: Vec<f64> = self
            .times
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        geom::median(&mut d).unwrap_or(1.0 / DEFAULT_FPS)
    }
    /// Frames [a, b) as a take of their own, clock kept (times still count from the original first frame).
    pub fn slice(&self, a: usize, b: usize) -> Take {
        let nj = self.n_joints();
        let (a, b) = (a.min(self.n_frames()), b.min(self.n_frames()));
        Take {
            times: self.times[a..b].to_vec(),
            positions: self.positions[a * nj..b * nj].to_vec(),
            tracking: self.tracking[a * nj..b * nj].to_vec(),
            lines: self
                .lines
                .get(a..b)
                .map(<[usize]>::to_vec)
                .unwrap_or_default(),
            ..self.clone()
        }
    }
}

/// Guess the format from the extension, then from the first bytes.
pub fn sniff_format(path: &Path, bytes: &[u8]) -> Result<Format> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "bvh" => return Ok(Format::Bvh),
        "c3d" => return Ok(Format::C3d),
        "json" => return Ok(Format::AzureJson),
        "csv" => return Ok(kinect_v2_csv::sniff(bytes).unwrap_or(Format::Csv)),
        "skeleton" => return Ok(Format::NtuSkeleton),
        // MSR Action3D's own file names, so a damaged file gets the layout's messages, not "unknown format".
        "txt" if path.to_string_lossy().to_ascii_lowercase().ends_with("_skeleton3d.txt") => {
            return Ok(Format::MsrAction3d)
        }
        // A table with a header of joint columns is read as a CSV whatever its extension: Excel saves its
        // tab-separated "Unicode Text" export as .txt.
        "txt" | "dat" | "skel" => return text::sniff(bytes).or_else(|| msr_action3d::sniff(bytes).then_some(Format::MsrAction3d)).or_else(|| csv::has_header_of_joints(bytes).then_some(Format::Csv)).ok_or_else(|| Error::UnknownFormat {
            path: path.to_path_buf(),
            hint: "a .txt take must be UTKinect (frame id + 20 x 3 numbers), the Kinect v2 body stream (frame, time, 25 x 8 numbers), MSR Action3D (20 lines of x y z confidence a frame) or a table whose header names joint columns".into(),
        }),
        _ => {}
    }
    if c3d::is_c3d(bytes) {
        return Ok(Format::C3d);
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let t = head.trim_start();
    if t.starts_with("HIERARCHY") {
        return Ok(Format::Bvh);
    }
    if t.starts_with('{') {
        return Ok(Format::AzureJson);
    }
    if let Some(f) = text::sniff(bytes) {
        return Ok(f);
    }
    if ntu::sniff(bytes) {
        return Ok(Format::NtuSkeleton);
    }
    if msr_action3d::sniff(bytes) {
        return Ok(Format::MsrAction3d);
    }
    if let Some(f) = kinect_v2_csv::sniff(bytes) {
        return Ok(f);
    }
    if t.lines()
        .next()
        .is_some_and(|l| l.contains([',', ';', '\t']) && l.chars().any(|c| c.is_ascii_alphabetic()))
    {
        return Ok(Format::Csv);
    }
    Err(Error::UnknownFormat {
        path: path.to_path_buf(),
        hint: format!(
            "extension '.{ext}' and content match no reader; use --format {}",
            Format::FILE_FORMATS.map(Format::name).join("|")
        ),
    })
}

/// Parse bytes of a known format (following the body seen most where a file has several).
pub fn parse(bytes: &[u8], format: Format) -> Result<RawTake> {
    parse_body(bytes, format, None)
}

/// [`parse`], following body `body` in layouts with several (NTU, Azure); an error for other layouts.
pub fn parse_body(bytes: &[u8], format: Format, body: Option<u64>) -> Result<RawTake> {
    if body.is_some() && !matches!(format, Format::NtuSkeleton | Format::AzureJson) {
        return Err(Error::InvalidArgument(format!(
            "--body applies to layouts with several bodies (ntu-skeleton, azure-json), not {}",
            format.name()
        )));
    }
    match format {
        Format::Csv => csv::parse(bytes),
        Format::UtKinect | Format::KinectV2Stream => text::parse(bytes, format),
        Format::Bvh => bvh::parse(bytes),
        Format::AzureJson => azure::parse(bytes, body),
        Format::NtuSkeleton => ntu::parse(bytes, body),
        Format::MsrAction3d => msr_action3d::parse(bytes),
        Format::Msrc12 => msrc12::parse(bytes),
        Format::KinectV2Csv => kinect_v2_csv::parse(bytes),
        Format::C3d => c3d::parse(bytes),
        Format::Array => Err(Error::InvalidArgument(
            "format 'array' is for positions passed in memory, not a file layout".into(),
        )),
    }
}

/// A take from positions in memory (frame-major `n_frames * joint_names.len()`, in the units and axes given by
/// `opts` or detected as for files) with optional per-frame times in seconds (else `opts.fps`, default 30).
/// Validation, unit/axis detection and role mapping are the file readers' own, so an array behaves exactly
/// like the same numbers read from a CSV.
pub fn from_positions(
    joint_names: Vec<String>,
    positions: Vec<Vec3>,
    times: Option<Vec<f64>>,
    opts: &ReadOptions,
) -> Result<Take> {
    let nj = joint_names.len();
    if nj == 0 || !positions.len().is_multiple_of(nj) {
        return Err(Error::InvalidArgument(format!(
            "{} positions do not split into frames of {nj} joints",
            positions.len()
        )));
    }
    let nf = positions.len() / nj;
    if let Some(t) = &times {
        if t.len() != nf {
            return Err(Error::InvalidArgument(format!(
                "{} times for {nf} frames",
                t.len()
            )));
        }
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(Error::BadValue {
                at: Location::frame(i),
                message: "time is not finite".into(),
            });
        }
        if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::BadValue {
                at: Location::frame(i + 1),
                message: format!("time goes backwards ({} s after {} s)", t[i + 1], t[i]),
            });
        }
    }
    let mut raw = RawTake::new(Format::Array, joint_names);
    // Arrays come from anywhere (Blender's BVH importer keeps a CMU file's own units): every unit is a
    // candidate for the leg-length rule.
    raw.units_allowed = vec![Units::M, Units::Cm, Units::Mm, Units::Inch, Units::Cmu];
    raw.positions = positions;
    raw.times = times;
    raw.finish(None, opts)
}

/// Read a take from bytes (the file name is only used for messages and format sniffing). UTF-16 text is decoded
/// first ([`encoding`]); its encoding is the take's `text_encoding` metadata, so writers can give it back so.
pub fn read_bytes(bytes: &[u8], path: &Path, opts: &ReadOptions) -> Result<Take> {
    let (bytes, enc) = encoding::to_utf8(bytes).map_err(|e| e.in_file(path))?;
    let bytes = &*bytes;
    let format = match opts.format {
        Some(f) => f,
        None => sniff_format(path, bytes)?,
    };
    let raw = parse_body(bytes, format, opts.body).map_err(|e| e.in_file(path))?;
    let mut take = raw.finish(Some(path), opts).map_err(|e| e.in_file(path))?;
    if enc != encoding::Encoding::Utf8 {
        take.metadata
            .insert("text_encoding".into(), enc.name().into());
    }
    Ok(take)
}

/// Read a take from a file.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Take> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(&bytes, path, opts)
}
