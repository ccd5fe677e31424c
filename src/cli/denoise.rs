//! `footplant denoise`: the filtered take as CSV in the input's own layout.

use super::{filter, read_options, FilterArg, ReadArgs};
use clap::Args;
use footplant::error::{Error, Result};
use footplant::take;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct DenoiseArgs {
    take: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, value_enum, default_value = "abf")]
    filter: FilterArg,
    #[command(flatten)]
    read: ReadArgs,
}

pub(crate) fn cmd_denoise(a: DenoiseArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    let bytes = std::fs::read(&a.take).map_err(|e| Error::io(&a.take, e))?;
    let take = take::read_bytes(&bytes, &a.take, &ro)?;
    let settings = footplant::signal::denoise::FilterSettings {
        kind: filter(a.filter),
        ..Default::default()
    };
    let s = footplant::signal::sampling::Samples::from_take(&take);
    let filtered = footplant::signal::denoise::denoise(&s, &settings);
    let nj = take.n_joints();
    let mut per_frame = Vec::with_capacity(take.n_frames() * nj);
    for f in 0..take.n_frames() {
        let i = s.frame_to_sample[f];
        per_frame.extend_from_slice(&filtered[i * nj..(i + 1) * nj]);
    }
    let out = footplant::output::positions_csv(&take, &bytes, &per_frame)
        .map_err(|e| e.in_file(&a.take))?;
    footplant::output::write_atomic(&a.output, &footplant::output::encoded_like(&take, &out))
}
