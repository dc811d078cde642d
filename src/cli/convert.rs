//! `snell pov`: an NFF scene in POV-Ray's scene language, for the benchmark against
//! POV-Ray 3.7 (tests/bench/povray.py).

use crate::input::{MAX_SCENE_BYTES, read_text};
use crate::output::{Target, check_outputs, write_text_atomically};
use crate::pov::to_pov;
use crate::scene::Format;
use crate::scene::nff::Nff;
use crate::settings::SPD_DEPTH;
use anyhow::{Context, Result, bail};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct PovArgs {
    /// The NFF scene.
    pub scene: PathBuf,
    /// Where to write the POV-Ray scene.
    #[arg(short, long, value_name = "OUT.pov")]
    pub output: PathBuf,
    /// POV-Ray's max_trace_level, 1 to 256, the eye ray being depth 1.
    #[arg(long, default_value_t = SPD_DEPTH, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub max_depth: u32,
}

pub fn run(args: &PovArgs) -> Result<()> {
    let format = Format::of(&args.scene)?;
    if format != Format::Nff {
        bail!(
            "{}: snell pov converts NFF scenes (.nff) only; a {} scene has no POV-Ray form",
            args.scene.display(),
            if format == Format::Ray { ".ray" } else { "TOML" }
        );
    }
    check_outputs(
        &[Target {
            flag: "-o",
            path: &args.output,
        }],
        std::slice::from_ref(&args.scene),
    )?;
    let text = read_text(&args.scene, MAX_SCENE_BYTES, "a scene")?;
    let nff = Nff::read(&text, &args.scene).context("cannot load the scene")?;
    let pov = to_pov(&nff, args.max_depth);
    write_text_atomically(&args.output, &pov)?;
    Ok(())
}
