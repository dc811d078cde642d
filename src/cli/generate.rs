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
    /// Recursion depth (sphereflake 0–7, tetra 0–10), or the SPD size factor (rings
    /// 1–40, gears 1–16, lattice 1–60, shells 1–12, jacks 1–7, sombrero 1–6)
    /// [default: the size the SPD publishes: 4, 6, 7, 4, 12, 5, 1 and 1]
    #[arg(long)]
    pub depth: Option<u32>,
    /// Where to write the NFF file [default: standard output].
    #[arg(short, long, value_name = "OUT.nff")]
    pub output: Option<PathBuf>,
}

pub fn run(args: &GenerateArgs) -> Result<()> {
    let max = args.kind.max_depth();
    let depth = args.depth.unwrap_or(args.kind.default_depth());
    if depth > max {
        bail!(
            "--depth {depth} is too deep for {:?}: at most {max} ({} primitives)",
            args.kind,
            args.kind.primitives(max)
        );
    }
    if depth < args.kind.min_depth() {
        bail!("--depth 0 makes no {:?}: the size factor is at least 1", args.kind);
    }
    if let Some(out) = &args.output {
        check_outputs(&[Target { flag: "-o", path: out }], &[])?;
    }
    let text = args.kind.nff(depth);
    match &args.output {
        None => super::print_stdout(&text)?,
        Some(out) => write_text_atomically(out, &text)?,
    }
    Ok(())
}
