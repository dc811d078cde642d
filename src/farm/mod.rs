//! Rendering one frame as tiles on a Slurm cluster (docs/farm.md).
//!
//! `snell farm submit` plans the tiles (full-width strips of rows, balanced by a cheap
//! pre-pass's cost per row), writes the plan into a farm folder beside the output, and
//! submits a job array of tile renders and a merge job that waits for them. Each tile
//! is an ordinary `snell render --crop`, so a retried tile gives the same bits, and the
//! merge is `snell merge`, so the frame is bit-identical to a single-process render.
//!
//! The farm folder, `OUT.exr.farm/` (it must be on a filesystem every node sees):
//! - `plan.json`: the scene, the output, the render flags, the tiles and the jobs;
//! - `tiles/tile-<i>.exr`: the finished tiles, each written atomically;
//! - `logs/tile-<i>.log`, `logs/merge-<job>.log`: what each job printed;
//! - `tile.sh`, `merge.sh`: the batch scripts sbatch runs.

pub mod plan;
pub mod slurm;

pub use plan::{Plan, Tile, plan_strips, row_costs};
