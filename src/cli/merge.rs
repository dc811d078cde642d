//! `snell merge`: join the crops of one render into the whole image.

use crate::output::merge::merge;
use crate::output::{Target, check_outputs};
use anyhow::{Result, bail};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The crops (EXRs written by `snell render --crop`), in any order.
    #[arg(required = true, value_name = "CROP.exr")]
    pub crops: Vec<PathBuf>,
    /// The whole image.
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: PathBuf,
    /// Compression threads [default: all cores].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=crate::options::MAX_THREADS as i64))]
    pub threads: Option<u32>,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    crate::interrupt::install();
    if !args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("output {} must end in .exr", args.output.display());
    }
    check_outputs(
        &[Target {
            flag: "-o",
            path: &args.output,
        }],
        &args.crops,
    )?;
    merge(&args.crops, &args.output, args.threads.map(|n| n as usize))?;
    Ok(())
}
