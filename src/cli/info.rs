//! `footplant info`: what a take is (layout, units, sampling, floor, noise, tracking), as text or JSON.

use super::{for_each_take, read_options, ReadArgs};
use clap::Args;
use footplant::error::Result;
use footplant::pipeline;
use footplant::take::{self, Take};
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct InfoArgs {
    #[arg(required = true)]
    takes: Vec<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    read: ReadArgs,
}

pub(crate) fn info_json(take: &Take) -> Result<serde_json::Value> {
    let mut a = pipeline::analyse(take, &footplant::signal::denoise::FilterSettings::default())?;
    // With track breaks each stretch has its own floor; the longest one's is the take's.
    let stretches = if take.glitches.breaks.is_empty() {
        Vec::new()
    } else {
        pipeline::stretch_grounds(take, &footplant::signal::denoise::FilterSettings::default())?
    };
    if let Some(l) = stretches.iter().max_by_key(|s| s.end - s.start) {
        a.ground = l.ground;
    }
    let s = &a.samples;
    let nj = take.n_joints();
    let dts: Vec<f64> = s.times.windows(2).map(|w| w[1] - w[0]).collect();
    let mdt = s.median_dt();
    let irregular = dts
        .iter()
        .filter(|d| (**d - mdt).abs() > 0.25 * mdt)
        .count();
    let mut joints = Vec::new();
    for j in 0..nj {
        let count = |st: take::Tracking| {
            (0..take.n_frames())
                .filter(|f| take.state(*f, j) == st)
                .count()
        };
        joints.push(serde_json::json!({
            "name": take.joint_names[j],
            "role": take.roles.role_of(j).map(|r| r.name()),
            "tracked": count(take::Tracking::Tracked),
            "inferred": count(take::Tracking::Inferred),
            "missing": count(take::Tracking::Missing),
        }));
    }
    let noise = |r: take::Role| {
        take.joint(r)
            .and_then(|j| footplant::signal::denoise::noise_sigma(s, j))
    };
    Ok(serde_json::json!({
        "path": take.path.as_ref().map(|p| p.display().to_string()),
        "format": take.format.name(),
        "skeleton": take.skeleton.name(),
        "frames": take.n_frames(),
        "samples": s.len(),
        "duration_s": take.times.last().copied().unwrap_or(0.0),
        "units": take.units.name(),
        "up_axis": take.up.name(),
        "time_source": take.time_source,
        "sampling": {
            "median_dt_s": mdt,
            "fps": 1.0 / mdt,
            "min_dt_s": dts.iter().copied().fold(f64::INFINITY, f64::min),
            "max_dt_s": dts.iter().copied().fold(0.0, f64::max),
            "irregular_steps": irregular,
            "repeated_times": s.repeated_times,
            "repeated_poses": s.repeated_poses,
        },
        "floor": {
            "source": a.ground.source,
            "normal": a.ground.plane.normal,
            "offset_m": a.ground.plane.d,
            "residual_m": a.ground.residual_m,
            "inlier_fraction": a.ground.inlier_fraction,
            "tilt_from_skeleton_deg": a.ground.tilt_from_skeleton_deg,
        },
        "noise_m": {
            "left_toe": noise(take::Role::LeftToe),
            "right_toe": noise(take::Role::RightToe),
            "left_ankle": noise(take::Role::LeftAnkle),
            "right_ankle": noise(take::Role::RightAnkle),
            "pelvis": noise(take::Role::Pelvis),
        },
        "filled_values": a.filled,
        "bodies": take::bodies::listed(&take.metadata)
            .into_iter()
            .map(|(id, n)| serde_json::json!({
                "id": id,
                "frames": n,
                "followed": take::bodies::followed(&take.metadata) == Some(id),
            }))
            .collect::<Vec<_>>(),
        "warning": take.glitches.summary(),
        "glitches": take.glitches,
        "stretches": stretches,
        "metadata": take.metadata,
        "joints": joints,
    }))
}

pub(crate) fn info_text(v: &serde_json::Value) -> String {
    let g = |p: &str| v.pointer(p).cloned().unwrap_or(serde_json::Value::Null);
    let f = |p: &str| g(p).as_f64().unwrap_or(f64::NAN);
    let mut s = String::new();
    use std::fmt::Write;
    let _ = writeln!(s, "{}", g("/path").as_str().unwrap_or("<take>"));
    // The text dialect where it is not plain comma-separated UTF-8, so a user sees how the file was read.
    let meta = |k: &str| g(&format!("/metadata/{k}"));
    let mut dialect = String::new();
    if let Some(d) = meta("csv_delimiter").as_str() {
        let d = if d == "\t" {
            "tab".to_string()
        } else {
            format!("'{d}'")
        };
        let _ = write!(dialect, "; {d} separated");
    }
    if meta("csv_decimal").as_str() == Some(",") {
        dialect.push_str(", decimal comma");
    }
    if let Some(e) = meta("text_encoding").as_str() {
        let _ = write!(dialect, "; {e}");
    }
    let _ = writeln!(
        s,
        "  layout     {} ({} skeleton{dialect})",
        g("/format").as_str().unwrap_or(""),
        g("/skeleton").as_str().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "  units      {} (up axis {})",
        g("/units").as_str().unwrap_or(""),
        g("/up_axis").as_str().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "  frames     {} rows, {} distinct samples, {:.2} s",
        g("/frames"),
        g("/samples"),
        f("/duration_s")
    );
    let _ = writeln!(
        s,
        "  sampling   {:.2} fps median (dt {:.1} ms, min {:.1}, max {:.1}); {} irregular steps, {} repeated times, {} repeated poses; clock {}",
        f("/sampling/fps"),
        1e3 * f("/sampling/median_dt_s"),
        1e3 * f("/sampling/min_dt_s"),
        1e3 * f("/sampling/max_dt_s"),
        g("/sampling/irregular_steps"),
        g("/sampling/repeated_times"),
        g("/sampling/repeated_poses"),
        g("/time_source")
    );
    let n = g("/floor/normal");
    let _ = writeln!(
        s,
        "  floor      {} normal [{:.3}, {:.3}, {:.3}] offset {:.3} m, residual {:.1} mm, {:.0}% inliers, {:.1} deg from skeleton up",
        g("/floor/source").as_str().unwrap_or(""),
        n[0].as_f64().unwrap_or(f64::NAN),
        n[1].as_f64().unwrap_or(f64::NAN),
        n[2].as_f64().unwrap_or(f64::NAN),
        f("/floor/offset_m"),
        1e3 * f("/floor/residual_m"),
        100.0 * f("/floor/inlier_fraction"),
        f("/floor/tilt_from_skeleton_deg")
    );
    let _ = writeln!(
        s,
        "  noise      toes {:.1} / {:.1} mm, ankles {:.1} / {:.1} mm, pelvis {:.1} mm (3D, MAD of second differences)",
        1e3 * f("/noise_m/left_toe"),
        1e3 * f("/noise_m/right_toe"),
        1e3 * f("/noise_m/left_ankle"),
        1e3 * f("/noise_m/right_ankle"),
        1e3 * f("/noise_m/pelvis")
    );
    let bodies = g("/bodies");
    if let Some(b) = bodies.as_array().filter(|b| !b.is_empty()) {
        let list: Vec<String> = b
            .iter()
            .map(|b| {
                format!(
                    "{} ({} frames{})",
                    b["id"],
                    b["frames"],
                    if b["followed"] == true {
                        ", followed"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "  bodies     {} (choose with --body ID)",
            list.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "  joints     name (role): tracked / inferred / missing frames"
    );
    for j in g("/joints").as_array().into_iter().flatten() {
        let role = j["role"]
            .as_str()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "    {}{}: {} / {} / {}",
            j["name"].as_str().unwrap_or(""),
            role,
            j["tracked"],
            j["inferred"],
            j["missing"]
        );
    }
    s
}

pub(crate) fn cmd_info(a: InfoArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    let mut all = Vec::new();
    for_each_take(&a.takes, true, |p| {
        let take = take::read(p, &ro)?;
        super::warn_glitches(p, &take);
        let v = info_json(&take).map_err(|e| e.in_file(p))?;
        if !a.json {
            print!("{}", info_text(&v));
        }
        all.push(v);
        Ok(String::new())
    })?;
    if a.json {
        let v = if all.len() == 1 {
            all.remove(0)
        } else {
            serde_json::Value::Array(all)
        };
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    Ok(())
}
