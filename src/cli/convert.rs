//! `snell pov`: an NFF scene in POV-Ray's scene language, for the benchmark against
//! POV-Ray 3.7 (tests/bench/povray.sh).

use crate::output::write_text_atomically;
use crate::pov::to_pov;
use crate::scene::nff::Nff;
use crate::settings::SPD_DEPTH;
use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct PovArgs {
    /// The NFF scene.
    pub scene: PathBuf,
    /// Where to write the POV-Ray scene.
    #[arg(short, long, value_name = "OUT.pov")]
    pub output: PathBuf,
    /// POV-Ray's max_trace_level, the eye ray being depth 1.
    #[arg(long, default_value_t = SPD_DEPTH)]
    pub max_depth: u32,
}

pub fn run(args: &PovArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.scene).with_context(|| format!("cannot read {}", args.scene.display()))?;
    let nff = Nff::read(&text, &args.scene).context("cannot load the scene")?;
    let pov = to_pov(&nff, args.max_depth);
    write_text_atomically(&args.output, &pov)?;
    Ok(())
}
