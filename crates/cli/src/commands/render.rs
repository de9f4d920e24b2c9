//! `telecube render`: turn a trace (JSON lines from `telecube run --trace`), a
//! recording (an MCAP file from `lattice_world`'s `record` or `telecube run
//! --mcap`: its world states) or a single state (one Snapshot as JSON) into
//! pictures: a PNG of one tick, an animated GIF, or a numbered PNG sequence.

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_world::{Snapshot, TraceLine};

#[derive(clap::Args)]
pub struct Args {
    /// Trace (JSON lines of {"trial", "state"}), recording (.mcap) or state (one Snapshot) file.
    #[arg(value_name = "FILE")]
    input: PathBuf,
    /// Output: FILE.png (one tick) or FILE.gif (animation).
    #[arg(long, short, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also write every drawn frame as DIR/frame-NNNN.png.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// Which trial of the trace to draw (of a recording: its episodes in order).
    #[arg(long, default_value_t = 0)]
    trial: u32,
    /// The tick a PNG shows (default: the last).
    #[arg(long)]
    tick: Option<u64>,
    /// Draw every Nth tick in animations (default: about 100 frames in all).
    #[arg(long)]
    every: Option<usize>,
    /// Picture width in pixels (200 to 4096).
    #[arg(long, default_value_t = 900, value_parser = clap::value_parser!(u32).range(200..=4096))]
    width: u32,
    /// Milliseconds per GIF frame (10 to 60000).
    #[arg(long, default_value_t = 80, value_parser = clap::value_parser!(u32).range(10..=60_000))]
    delay: u32,
}

/// The world states of episode `a.trial` of a recording: an episode starts
/// where the tick does not go up.
fn recorded_states(a: &Args, bytes: &[u8]) -> Result<Vec<Snapshot>> {
    let recorded = telecube_msgs::recording::world_states(bytes)
        .with_context(|| format!("{}: not a readable recording", a.input.display()))?;
    let mut episode = 0u32;
    let mut last_tick = None;
    let mut states = Vec::new();
    for (_, state) in recorded {
        if last_tick.is_some_and(|t| state.tick <= t) {
            episode += 1;
        }
        last_tick = Some(state.tick);
        if episode == a.trial {
            states.push(telecube_msgs::protocol::snapshot_from_world_state(&state));
        }
    }
    if states.is_empty() {
        bail!("{} holds no world state of episode {} ({} episodes)", a.input.display(), a.trial, episode + 1);
    }
    Ok(states)
}

fn read_states(a: &Args) -> Result<Vec<Snapshot>> {
    let bytes = std::fs::read(&a.input).with_context(|| format!("cannot read {}", a.input.display()))?;
    if bytes.starts_with(b"\x89MCAP") {
        return recorded_states(a, &bytes);
    }
    let text = String::from_utf8(bytes)
        .with_context(|| format!("{}: not text, nor a recording", a.input.display()))?;
    if let Ok(one) = serde_json::from_str::<Snapshot>(&text) {
        return Ok(vec![one]);
    }
    let mut states = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let t = TraceLine::parse(line)
            .with_context(|| format!("{}:{}: not a trace line or state", a.input.display(), n + 1))?;
        if t.trial == a.trial {
            states.push(t.state);
        }
    }
    if states.is_empty() {
        bail!("{} holds no state of trial {}", a.input.display(), a.trial);
    }
    Ok(states)
}

pub fn run(a: Args) -> Result<ExitCode> {
    if a.out.is_none() && a.frames.is_none() {
        bail!("say where to draw: --out FILE.png|FILE.gif and/or --frames DIR");
    }
    let states = read_states(&a)?;
    let every = a.every.unwrap_or((states.len() / 100).max(1)).max(1);
    let mut frames: Vec<Snapshot> = states.iter().step_by(every).cloned().collect();
    if frames.last() != states.last() {
        frames.push(states.last().expect("non-empty").clone());
    }
    let label = format!("trial {}  ", a.trial);
    if let Some(out) = &a.out {
        match out.extension().and_then(|e| e.to_str()) {
            Some("gif") => {
                crate::outputs::picture(out, false, |p| {
                    Ok(telecube_render::world::gif(p, &frames, &label, a.width, a.delay)?)
                })?;
                println!("wrote {} ({} frames)", out.display(), frames.len());
            }
            Some("png") => {
                let snap = match a.tick {
                    Some(t) => states.iter().find(|s| s.tick == t).with_context(|| format!("no tick {t}"))?,
                    None => states.last().expect("non-empty"),
                };
                crate::outputs::picture(out, false, |p| {
                    Ok(telecube_render::world::png(p, snap, &label, a.width)?)
                })?;
                println!("wrote {} (tick {})", out.display(), snap.tick);
            }
            _ => bail!("--out must end in .png or .gif"),
        }
    }
    if let Some(dir) = &a.frames {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (i, snap) in frames.iter().enumerate() {
            crate::outputs::picture(&dir.join(format!("frame-{i:04}.png")), false, |p| {
                Ok(telecube_render::world::png(p, snap, &label, a.width)?)
            })?;
        }
        println!("wrote {} frames to {}", frames.len(), dir.display());
    }
    Ok(ExitCode::SUCCESS)
}
