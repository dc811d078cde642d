//! The command line: flags parsed by clap, turned into validated settings, then the
//! work. `main.rs` only calls [`run`] and prints its error chain.

mod colour;
mod convert;
mod farm;
mod generate;
mod merge;
mod render;

pub use colour::ColourArgs;
pub use convert::PovArgs;
pub use farm::FarmArgs;
pub use generate::GenerateArgs;
pub use merge::MergeArgs;
pub use render::RenderArgs;
pub(crate) use render::film_options;

use crate::scene::DEFAULT_SCENE;
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// snell: a spectral Whitted-style ray tracer that writes linear OpenEXR.
///
/// With no command, renders the built-in room scene to ./snell.exr.
#[derive(Debug, Parser)]
#[command(name = "snell", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene file (TOML .toml or NFF .nff; see docs/scene-format.md) to an EXR.
    Render(Box<RenderArgs>),
    /// Print, as JSON, the XYZ and RGB of one spectrum through the renderer's own
    /// colour pipeline (docs/radiometry.md), or the output colour spaces' matrices.
    Colour(ColourArgs),
    /// Write an NFF scene in POV-Ray's scene language (for tests/bench/povray.py).
    Pov(PovArgs),
    /// Join the crops of one render (`render --crop`) into the whole EXR, losslessly.
    Merge(MergeArgs),
    /// Render one frame as tiles on a Slurm cluster, and merge them (docs/farm.md).
    Farm(FarmArgs),
    /// Write a procedural NFF scene: a sphereflake, a Sierpinski tetrahedron, or one of the SPD's rings, gears, lattice, shells, jacks and sombrero.
    Generate(GenerateArgs),
}

/// The exit code for an error: 130 after a signal, 1 when a file could not be
/// written after the checks passed (a full disk, say), and 2, as for clap's usage
/// errors, for every bad input.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    use crate::output::OutputError;
    for cause in e.chain() {
        if cause.is::<crate::interrupt::Interrupted>() {
            return crate::interrupt::EXIT_CODE as u8;
        }
        match cause.downcast_ref::<OutputError>() {
            Some(OutputError::Interrupted(_)) => return crate::interrupt::EXIT_CODE as u8,
            Some(OutputError::Io { .. } | OutputError::Encode { .. }) => return 1,
            _ => {}
        }
    }
    2
}

/// Write `text` to standard output. A reader that has gone (`snell colour … | head`)
/// is not an error: there is nobody left to tell.
pub(crate) fn print_stdout(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// The command line, parsed. The course's form, `snell --in scene.ray --out
/// image.bmp …` with no command, is `snell render --in …`.
pub fn parse() -> Cli {
    let mut args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let course = args.get(1).is_some_and(|a| a.to_string_lossy().starts_with("--"))
        && args
            .iter()
            .any(|a| a == "--in" || a.to_string_lossy().starts_with("--in="));
    if course {
        args.insert(1, "render".into());
    }
    Cli::parse_from(args)
}

/// Run the command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Render(args)) => render::run(&args, None),
        Some(Command::Colour(args)) => colour::run(&args),
        Some(Command::Pov(args)) => convert::run(&args),
        Some(Command::Generate(args)) => generate::run(&args),
        Some(Command::Merge(args)) => merge::run(&args),
        Some(Command::Farm(args)) => farm::run(&args),
        None => {
            let args = RenderArgs {
                scene: Some(PathBuf::from("<built-in room scene>")),
                output: Some("snell.exr".into()),
                ..Default::default()
            };
            render::run(&args, Some(DEFAULT_SCENE))
        }
    }
}
