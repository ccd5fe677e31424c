//! Biovision hierarchy (BVH) with any skeleton.
//!
//! Forward kinematics gives world positions of every joint and end site (end sites are named `<Parent>_End`).
//! Rotations are applied in the order the CHANNELS line lists them (`Zrotation Yrotation Xrotation` means
//! R = Rz * Ry * Rx on column vectors), any of the six orders. Position channels may sit on any joint; where a
//! joint has them they *replace* the OFFSET components they name, which is how Blender's importer reads them and
//! what the Bandai-Namco files need (6 channels on every joint, positions equal to the offsets).

use super::{Format, RawTake, Tracking, Units};
use crate::error::{shown, Error, Location, Result};
use nalgebra::{Matrix3, Rotation3, Vector3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Pos(usize),
    Rot(usize),
}

#[derive(Debug)]
struct Node {
    name: String,
    parent: Option<usize>,
    offset: [f64; 3],
    channels: Vec<Channel>,
    /// Index of this node's first channel in a motion line.
    first_channel: usize,
}

struct Tokens<'a> {
    toks: Vec<(&'a str, usize)>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self, what: &str) -> Result<(&'a str, usize)> {
        let t = self.toks.get(self.pos).copied().ok_or_else(|| {
            let line = self.toks.last().map(|t| t.1).unwrap_or(0);
            Error::format(
                Location::line(line),
                format!("unexpected end of file: expected {what}"),
            )
        })?;
        self.pos += 1;
        Ok(t)
    }
    fn peek(&self) -> Option<&'a str> {
        self.toks.get(self.pos).map(|t| t.0)
    }
    fn expect(&mut self, word: &str) -> Result<usize> {
        let (t, line) = self.next(word)?;
        if !t.eq_ignore_ascii_case(word) {
            return Err(Error::format(
                Location::line(line),
                format!("expected '{word}', found '{}'", shown(t)),
            ));
        }
        Ok(line)
    }
    fn number(&mut self, what: &str) -> Result<f64> {
        let (t, line) = self.next(what)?;
        let v: f64 = t.parse().map_err(|_| {
            Error::format(
                Location::line(line),
                format!("expected a number for {what}, found '{}'", shown(t)),
            )
        })?;
        if !v.is_finite() {
            return Err(Error::BadValue {
                at: Location::line(line),
                message: format!("{what} is not finite"),
            });
        }
        Ok(v)
    }
}

/// Deepest joint nesting accepted. Real skeletons are under 30 deep (fingers included); the limit keeps a
/// corrupt or hostile file from overflowing the stack of the recursive parser (an abort, not an error).
const MAX_DEPTH: usize = 256;

/// Parse one JOINT/ROOT body after its name, recursively. The per-joint work lives in helpers that are not
/// inlined, so each level of recursion costs little stack even in debug builds.
fn parse_joint(
    tk: &mut Tokens,
    nodes: &mut Vec<Node>,
    name: String,
    parent: Option<usize>,
    nch: &mut usize,
) -> Result<()> {
    let me = parse_joint_head(tk, nodes, name, parent, nch)?;
    loop {
        let (t, line) = tk.next("JOINT, End Site or '}'")?;
        if t.eq_ignore_ascii_case("joint") {
            let (n, _) = tk.next("joint name")?;
            parse_joint(tk, nodes, n.to_string(), Some(me), nch)?;
        } else if t.eq_ignore_ascii_case("end") {
            parse_end_site(tk, nodes, me, *nch)?;
        } else if t == "}" {
            return Ok(());
        } else {
            return Err(unexpected(t, line));
        }
    }
}

#[inline(never)]
fn unexpected(t: &str, line: usize) -> Error {
    // A channel name here means the CHANNELS count is smaller than the names listed after it.
    let hint = if channel(t).is_some() {
        " (more channel names than the CHANNELS count?)"
    } else {
        ""
    };
    Error::format(
        Location::line(line),
        format!(
            "expected JOINT, End Site or '}}', found '{}'{hint}",
            shown(t)
        ),
    )
}

fn channel(name: &str) -> Option<Channel> {
    match name.to_ascii_lowercase().as_str() {
        "xposition" => Some(Channel::Pos(0)),
        "yposition" => Some(Channel::Pos(1)),
        "zposition" => Some(Channel::Pos(2)),
        "xrotation" => Some(Channel::Rot(0)),
        "yrotation" => Some(Channel::Rot(1)),
        "zrotation" => Some(Channel::Rot(2)),
        _ => None,
    }
}

/// `{`, OFFSET and CHANNELS of a joint; pushes the node and returns its index.
#[inline(never)]
fn parse_joint_head(
    tk: &mut Tokens,
    nodes: &mut Vec<Node>,
    name: String,
    parent: Option<usize>,
    nch: &mut usize,
) -> Result<usize> {
    let line = tk.expect("{")?;
    let depth = std::iter::successors(parent, |p| nodes[*p].parent).count();
    if depth >= MAX_DEPTH {
        return Err(Error::format(
            Location::line(line),
            format!("joints nested more than {MAX_DEPTH} deep (corrupt hierarchy?)"),
        ));
    }
    tk.expect("OFFSET")?;
    let offset = [
        tk.number("OFFSET x")?,
        tk.number("OFFSET y")?,
        tk.number("OFFSET z")?,
    ];
    let me = nodes.len();
    nodes.push(Node {
        name,
        parent,
        offset,
        channels: Vec::new(),
        first_channel: *nch,
    });
    if tk
        .peek()
        .is_some_and(|t| t.eq_ignore_ascii_case("CHANNELS"))
    {
        tk.next("CHANNELS")?;
        let (t, line) = tk.next("channel count")?;
        let n: usize = t.parse().map_err(|_| {
            Error::format(
                Location::line(line),
                format!("expected a channel count, found '{}'", shown(t)),
            )
        })?;
        if n > 6 {
            return Err(Error::format(
                Location::line(line),
                format!("{n} channels on one joint; at most 6 exist"),
            ));
        }
        for _ in 0..n {
            let (c, line) = tk.next("channel name")?;
            let ch = channel(c).ok_or_else(|| {
                Error::format(
                    Location::line(line),
                    format!(
                        "unknown channel '{}' (wrong channel count on the CHANNELS line?)",
                        shown(c)
                    ),
                )
            })?;
            nodes[me].channels.push(ch);
        }
        *nch += n;
    }
    Ok(me)
}

/// `Site { OFFSET x y z }` after `End`; pushes the end site as `<Parent>_End`.
#[inline(never)]
fn parse_end_site(tk: &mut Tokens, nodes: &mut Vec<Node>, parent: usize, nch: usize) -> Result<()> {
    tk.expect("Site")?;
    tk.expect("{")?;
    tk.expect("OFFSET")?;
    let offset = [
        tk.number("OFFSET x")?,
        tk.number("OFFSET y")?,
        tk.number("OFFSET z")?,
    ];
    tk.expect("}")?;
    let name = format!("{}_End", nodes[parent].name);
    nodes.push(Node {
        name,
        parent: Some(parent),
        offset,
        channels: Vec::new(),
        first_channel: nch,
    });
    Ok(())
}

fn axis_rot(axis: usize, deg: f64) -> Matrix3<f64> {
    let a = deg.to_radians();
    let v = match axis {
        0 => Vector3::x_axis(),
        1 => Vector3::y_axis(),
        _ => Vector3::z_axis(),
    };
    *Rotation3::from_axis_angle(&v, a).matrix()
}

pub fn parse(bytes: &[u8]) -> Result<RawTake> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|b| **b == b'\n')
            .count()
            + 1;
        Error::format(Location::line(line), "not UTF-8 text")
    })?;
    let all_lines: Vec<&str> = text.lines().collect();
    let motion_line = all_lines
        .iter()
        .position(|l| l.trim().eq_ignore_ascii_case("MOTION"))
        .ok_or_else(|| {
            Error::format(
                Location::default(),
                "no MOTION section (is the file truncated?)",
            )
        })?;
    let mut toks = Vec::new();
    for (i, l) in all_lines[..motion_line].iter().enumerate() {
        for t in l.split_whitespace() {
            toks.push((t, i + 1));
        }
    }
    let mut tk = Tokens { toks, pos: 0 };
    tk.expect("HIERARCHY")?;
    let mut nodes = Vec::new();
    let mut nch = 0usize;
    while tk.peek().is_some() {
        tk.expect("ROOT")?;
        let (n, _) = tk.next("root name")?;
        parse_joint(&mut tk, &mut nodes, n.to_string(), None, &mut nch)?;
    }
    if nodes.is_empty() {
        return Err(Error::format(
            Location::line(1),
            "HIERARCHY has no ROOT joint",
        ));
    }
    // MOTION header.
    let mut li = motion_line + 1;
    let mut next_line = |what: &str| -> Result<(usize, &str)> {
        while li < all_lines.len() && all_lines[li].trim().is_empty() {
            li += 1;
        }
        if li >= all_lines.len() {
            return Err(Error::format(
                Location::line(li),
                format!("MOTION section ends before '{what}'"),
            ));
        }
        li += 1;
        Ok((li, all_lines[li - 1].trim()))
    };
    let (fl, frames_line) = next_line("Frames:")?;
    let n_frames: usize = frames_line
        .strip_prefix("Frames:")
        .and_then(|s| s.trim().parse().ok())
        .ok_or_else(|| {
            Error::format(
                Location::line(fl),
                format!("expected 'Frames: N', found '{}'", shown(frames_line)),
            )
        })?;
    let (tl, time_line) = next_line("Frame Time:")?;
    let frame_time: f64 = time_line
        .strip_prefix("Frame Time:")
        .and_then(|s| s.trim().parse().ok())
        .ok_or_else(|| {
            Error::format(
                Location::line(tl),
                format!(
                    "expected 'Frame Time: seconds', found '{}'",
                    shown(time_line)
                ),
            )
        })?;
    if !(frame_time.is_finite() && frame_time > 0.0) {
        return Err(Error::BadValue {
            at: Location::line(tl),
            message: format!("Frame Time must be positive, got {frame_time}"),
        });
    }
    if n_frames == 0 {
        return Err(Error::content(
            Location::line(fl),
            "the BVH has zero frames",
        ));
    }
    let names: Vec<String> = nodes.iter().map(|n| n.name.clone()).collect();
    let nj = nodes.len();
    let mut raw = RawTake::new(Format::Bvh, names);
    raw.units_allowed = vec![Units::M, Units::Cm, Units::Mm, Units::Inch, Units::Cmu];
    if raw.joint_names.iter().any(|n| n == "LHipJoint") {
        raw.units_hint = Some(Units::Cmu);
    }
    raw.native_fps = Some(1.0 / frame_time);
    raw.parents = Some(nodes.iter().map(|n| n.parent).collect());
    // Reserve for what the header announces, capped: a corrupt "Frames:" must not allocate gigabytes up front.
    raw.positions
        .reserve(n_frames.saturating_mul(nj).min(1 << 20));
    let mut vals = vec![0.0f64; nch];
    let mut globals: Vec<(Matrix3<f64>, Vector3<f64>)> =
        vec![(Matrix3::identity(), Vector3::zeros()); nj];
    let mut found = 0usize;
    let mut l = li;
    while found < n_frames {
        if l >= all_lines.len() {
            return Err(Error::format(
                Location::line(all_lines.len()),
                format!("truncated MOTION: 'Frames: {n_frames}' but only {found} frame lines"),
            ));
        }
        let line = all_lines[l].trim();
        l += 1;
        if line.is_empty() {
            continue;
        }
        let mut k = 0usize;
        for t in line.split_whitespace() {
            if k >= nch {
                k += 1;
                continue;
            }
            vals[k] = t.parse::<f64>().map_err(|_| {
                Error::format(
                    Location::line(l).with_column(format!("value {}", k + 1)),
                    format!("not a number: '{}'", shown(t)),
                )
            })?;
            k += 1;
        }
        if k != nch {
            return Err(Error::format(
                Location::line(l),
                format!("{k} values on a frame line where the hierarchy has {nch} channels"),
            ));
        }
        for (j, node) in nodes.iter().enumerate() {
            let mut tr = node.offset;
            let mut rot = Matrix3::identity();
            for (c, ch) in node.channels.iter().enumerate() {
                let v = vals[node.first_channel + c];
                match ch {
                    Channel::Pos(a) => tr[*a] = v,
                    Channel::Rot(a) => rot *= axis_rot(*a, v),
                }
            }
            let t = Vector3::new(tr[0], tr[1], tr[2]);
            globals[j] = match node.parent {
                None => (rot, t),
                Some(p) => {
                    let (pr, pt) = globals[p];
                    (pr * rot, pt + pr * t)
                }
            };
            let p = globals[j].1;
            raw.positions.push([p.x, p.y, p.z]);
            raw.tracking.push(Tracking::Tracked);
        }
        raw.lines.push(l);
        found += 1;
        super::check_positions(raw.positions.len(), bytes.len(), Location::line(l), nj)?;
    }
    raw.times = Some((0..n_frames).map(|i| i as f64 * frame_time).collect());
    raw.metadata.insert("bvh_channels".into(), nch.to_string());
    raw.metadata
        .insert("bvh_frame_time".into(), frame_time.to_string());
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Leg\n {\n  OFFSET 0 -1 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n  End Site\n  {\n   OFFSET 0 -1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n0 10 0 0 0 0 0 0 0\n1 10 0 90 0 0 90 0 0\n";

    #[test]
    fn fk_and_rotation_orders() {
        let raw = parse(TWO.as_bytes()).unwrap();
        assert_eq!(raw.joint_names, vec!["Hips", "Leg", "Leg_End"]);
        assert_eq!(raw.parents, Some(vec![None, Some(0), Some(1)]));
        assert_eq!(raw.n_frames(), 2);
        let p = |f: usize, j: usize| raw.positions[f * 3 + j];
        assert_eq!(p(0, 2), [0.0, 8.0, 0.0]);
        // Frame 1: root at (1,10,0) turned 90 deg about z; the leg offset (0,-1,0) becomes (1,0,0);
        // the leg's own 90 deg about x (in the rotated frame) turns (0,-1,0) into (0,0,-1), then root z-rotation.
        let leg = p(1, 1);
        assert!(
            (leg[0] - 2.0).abs() < 1e-9 && (leg[1] - 10.0).abs() < 1e-9,
            "{leg:?}"
        );
        let end = p(1, 2);
        assert!(
            (end[0] - 2.0).abs() < 1e-9
                && (end[1] - 10.0).abs() < 1e-9
                && (end[2] + 1.0).abs() < 1e-9,
            "{end:?}"
        );
        assert_eq!(raw.times.as_deref(), Some(&[0.0, 0.5][..]));
    }

    #[test]
    fn malformed_bvh_errors() {
        let no_motion = TWO.split("MOTION").next().unwrap();
        assert!(parse(no_motion.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("no MOTION"));
        let truncated = TWO.rsplit_once("1 10").unwrap().0;
        assert!(parse(truncated.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("truncated"));
        let wrong = TWO.replace("0 10 0 0 0 0 0 0 0", "0 10 0 0 0 0 0 0");
        let e = parse(wrong.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("8 values") && e.contains("line 19"), "{e}");
        let zero = TWO.replace("Frames: 2", "Frames: 0");
        assert!(parse(zero.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("zero frames"));
        let no_time = TWO.replace("Frame Time: 0.5\n", "");
        assert!(parse(no_time.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("Frame Time"));
        let bad_count = TWO.replace("CHANNELS 3 Xrotation", "CHANNELS 4 Xrotation");
        assert!(parse(bad_count.as_bytes()).is_err());
        let deep = format!(
            "HIERARCHY\nROOT a\n{{\nOFFSET 0 0 0\n{}{}MOTION\nFrames: 1\nFrame Time: 0.1\n\n",
            "JOINT a\n{\nOFFSET 0 0 0\n".repeat(100_000),
            "}\n".repeat(100_001)
        );
        assert!(parse(deep.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("nested more than"));
    }
}
