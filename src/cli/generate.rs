//! `snell generate`: procedural NFF scenes of growing size (src/generate.rs).

use crate::generate::Generator;
use crate::output::{Target, check_outputs, write_text_atomically};
use anyhow::{Result, bail};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// Which scene.
    #[arg(value_enum)]
    pub kind: Generator,
    /// Recursion depth: sphereflake 0–7, tetra 0–10.
    #[arg(long)]
    pub depth: u32,
    /// Where to write the NFF file [default: standard output].
    #[arg(short, long, value_name = "OUT.nff")]
    pub output: Option<PathBuf>,
}

pub fn run(args: &GenerateArgs) -> Result<()> {
    let max = match args.kind {
        Generator::Sphereflake => 7,
        Generator::Tetra => 10,
    };
    if args.depth > max {
        bail!(
            "--depth {} is too deep for {:?}: at most {max} ({} primitives)",
            args.depth,
            args.kind,
            args.kind.primitives(max)
        );
    }
    if let Some(out) = &args.output {
        check_outputs(&[Target { flag: "-o", path: out }], &[])?;
    }
    let text = args.kind.nff(args.depth);
    match &args.output {
        None => super::print_stdout(&text)?,
        Some(out) => write_text_atomically(out, &text)?,
    }
    Ok(())
}
