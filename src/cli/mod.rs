//! The command line: flags parsed by clap, turned into validated settings, then the
//! work. `main.rs` only calls [`run`] and prints its error chain.

mod colour;
mod convert;
mod generate;
mod render;

pub use colour::ColourArgs;
pub use convert::PovArgs;
pub use generate::GenerateArgs;
pub use render::RenderArgs;

use crate::scene::DEFAULT_SCENE;
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// snell: a spectral Whitted-style ray tracer that writes linear OpenEXR.
///
/// With no command, renders the built-in room scene to ./snell.exr.
#[derive(Debug, Parser)]
#[command(name = "snell", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene file (TOML, or NFF by its .nff extension; see
    /// docs/scene-format.md) to an EXR.
    Render(RenderArgs),
    /// Print, as JSON, the XYZ and RGB of one spectrum through the renderer's own
    /// colour pipeline (docs/radiometry.md), or the output colour spaces' matrices.
    Colour(ColourArgs),
    /// Write an NFF scene in POV-Ray's scene language (for tests/bench/povray.sh).
    Pov(PovArgs),
    /// Write a procedural NFF scene (a sphereflake or a Sierpinski tetrahedron).
    Generate(GenerateArgs),
}

/// Run the command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Render(args)) => render::run(&args, None),
        Some(Command::Colour(args)) => colour::run(&args),
        Some(Command::Pov(args)) => convert::run(&args),
        Some(Command::Generate(args)) => generate::run(&args),
        None => {
            let args = RenderArgs {
                scene: PathBuf::from("<built-in room scene>"),
                output: Some("snell.exr".into()),
                ..Default::default()
            };
            render::run(&args, Some(DEFAULT_SCENE))
        }
    }
}
