//! `snell farm`: one frame as tiles on a Slurm cluster (docs/farm.md).

use crate::farm::plan::{Job, PLAN_VERSION, equal_strips};
use crate::farm::slurm::{SlurmOptions, sbatch, scancel, squeue};
use crate::farm::{Plan, plan_strips, row_costs};
use crate::output::{Target, check_outputs};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct FarmArgs {
    #[command(subcommand)]
    pub command: FarmCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum FarmCommand {
    /// Plan the tiles and submit a job array of tile renders and a merge job that
    /// waits for them (afterok). Farm options come first; every other flag is a
    /// render flag, given to each tile's `snell render` (or put them after `--`).
    Submit(SubmitArgs),
    /// Show which tiles are done, pending, running or failed.
    Status(OutArg),
    /// Resubmit the tiles that are missing or failed, and the merge.
    Resume(ResumeArgs),
    /// Merge the finished tiles into the output (what the merge job runs).
    Merge(OutArg),
    /// Render one tile (what each array task runs).
    #[command(hide = true)]
    Tile(TileArgs),
}

#[derive(Debug, clap::Args)]
pub struct SubmitArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The whole frame; its tiles and logs go in OUT.exr.farm/ beside it, which every
    /// node must see (a shared filesystem).
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: PathBuf,
    /// How many tiles (full-width strips of rows), 1 to 10000.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub tiles: u32,
    /// How to cut the strips: `balanced` by a low-resolution pre-pass's cost per row,
    /// or `equal` heights.
    #[arg(long, value_enum, default_value_t = Split::Balanced)]
    pub split: Split,
    #[command(flatten)]
    pub slurm: SlurmOptions,
    /// Render flags (`--spp 64 --aov all` …), passed to every tile.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "RENDER FLAGS")]
    pub render_flags: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Split {
    Balanced,
    Equal,
}

#[derive(Debug, clap::Args)]
pub struct OutArg {
    /// The frame given to `snell farm submit -o`.
    #[arg(value_name = "OUT.exr")]
    pub output: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct ResumeArgs {
    #[arg(value_name = "OUT.exr")]
    pub output: PathBuf,
    #[command(flatten)]
    pub slurm: SlurmOptions,
}

#[derive(Debug, clap::Args)]
pub struct TileArgs {
    #[arg(value_name = "OUT.exr")]
    pub output: PathBuf,
    pub index: usize,
}

pub fn run(args: &FarmArgs) -> Result<()> {
    match &args.command {
        FarmCommand::Submit(a) => submit(a),
        FarmCommand::Status(a) => status(&a.output),
        FarmCommand::Resume(a) => resume(a),
        FarmCommand::Merge(a) => merge(&a.output),
        FarmCommand::Tile(a) => tile(a),
    }
}

/// Flags a tile render may not take: the farm sets the crop, and per-tile side files
/// would overwrite each other.
const NOT_FOR_TILES: [&str; 5] = ["--crop", "--checkpoint", "--preview", "--film-json", "--stats-json"];

/// The `snell render` command line of one tile, parsed (so bad flags fail at submit).
fn render_args(scene: &Path, out: &Path, crop: Option<&str>, flags: &[String]) -> Result<super::RenderArgs> {
    let mut argv: Vec<String> = vec!["snell".into(), "render".into()];
    argv.push(scene.display().to_string());
    argv.push("-o".into());
    argv.push(out.display().to_string());
    if let Some(c) = crop {
        argv.push("--crop".into());
        argv.push(c.into());
    }
    argv.extend(flags.iter().filter(|f| f.as_str() != "--").cloned());
    let cli = <super::Cli as clap::Parser>::try_parse_from(&argv).map_err(|e| {
        anyhow::anyhow!(
            "the render flags {} are not valid for `snell render`:\n{}",
            flags.join(" "),
            e.render()
        )
    })?;
    match cli.command {
        Some(super::Command::Render(a)) => Ok(*a),
        _ => bail!("the render flags do not make a render"),
    }
}

fn absolute(p: &Path) -> Result<PathBuf> {
    let dir = match p.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.to_owned(),
        None => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(&dir).with_context(|| format!("the folder of {} cannot be used", p.display()))?;
    Ok(dir.join(p.file_name().unwrap_or_default()))
}

/// A path as one word for `sh`, in single quotes.
fn sh_quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

fn write_script(path: &Path, body: &str) -> Result<()> {
    crate::output::write_text_atomically(path, body)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))?;
    }
    Ok(())
}

fn submit(a: &SubmitArgs) -> Result<()> {
    crate::interrupt::install();
    if !a.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("output {} must end in .exr", a.output.display());
    }
    for f in &a.render_flags {
        let name = f.split('=').next().unwrap_or("");
        if NOT_FOR_TILES.contains(&name) {
            bail!("{name} is not a farm render flag: the farm crops each tile itself, and side files would collide");
        }
    }
    // The render flags must make a valid render of this scene, now, not on the farm
    let scene_path = std::fs::canonicalize(&a.scene).with_context(|| format!("cannot read {}", a.scene.display()))?;
    let output = absolute(&a.output)?;
    let render = render_args(&scene_path, &output, None, &a.render_flags)?;
    let scene = Scene::load(&scene_path).context("cannot load the scene")?;
    let settings = RenderSettings::for_scene(&render.options, &scene)?;
    if settings.pixel_sampling == crate::settings::PixelSampling::Corners {
        bail!("--spd renders cannot be split into tiles (the SPD averages pixel corners); render them whole");
    }
    super::render::film_options(&render.exr, &settings)?;
    check_outputs(
        &[Target {
            flag: "-o",
            path: &output,
        }],
        &scene.inputs,
    )?;
    let folder = Plan::folder_of(&output);
    if Plan::path(&folder).exists() {
        bail!(
            "{} already holds a farm render of {}; see it with `snell farm status`, finish it with `snell farm resume`, or remove the folder to start again",
            folder.display(),
            output.display()
        );
    }
    for sub in ["tiles", "logs"] {
        std::fs::create_dir_all(folder.join(sub)).with_context(|| format!("cannot create {}", folder.display()))?;
    }

    // Plan the tiles
    let costs = row_costs(&scene, &settings);
    let tiles = match a.split {
        Split::Balanced => plan_strips(&costs, settings.width, a.tiles as usize),
        Split::Equal => equal_strips(&costs, settings.width, a.tiles as usize),
    };
    if tiles.len() < a.tiles as usize {
        eprintln!(
            "warning: the frame has {} rows, so it is split into {} tiles, not {}",
            settings.height,
            tiles.len(),
            a.tiles
        );
    }
    let snell = std::env::current_exe().context("cannot find the snell binary")?;
    let mut plan = Plan {
        version: PLAN_VERSION,
        snell: snell.clone(),
        scene: scene_path,
        output: output.clone(),
        render_args: a.render_flags.iter().filter(|f| f.as_str() != "--").cloned().collect(),
        width: settings.width,
        height: settings.height,
        tiles,
        jobs: Vec::new(),
    };
    write_script(
        &folder.join("tile.sh"),
        &format!(
            "#!/bin/sh\n# One tile of {}, written by `snell farm submit`.\nexec {} farm tile {} \"$SLURM_ARRAY_TASK_ID\"\n",
            output.display(),
            sh_quote(&snell),
            sh_quote(&output)
        ),
    )?;
    write_script(
        &folder.join("merge.sh"),
        &format!(
            "#!/bin/sh\n# The merge of {}'s tiles, written by `snell farm submit`.\nexec {} farm merge {}\n",
            output.display(),
            sh_quote(&snell),
            sh_quote(&output)
        ),
    )?;
    plan.save()?;
    let all: Vec<usize> = (0..plan.tiles.len()).collect();
    if let Err(e) = submit_jobs(&mut plan, &all, &[], &a.slurm) {
        if plan.jobs.is_empty() {
            // Nothing reached Slurm: leave nothing behind, so the same command can run again.
            let _ = std::fs::remove_dir_all(&folder);
            return Err(e.context(format!("nothing was submitted, and {} was removed", folder.display())));
        }
        return Err(e.context(format!(
            "the tiles were submitted (job {}) but not the merge: run `snell farm resume {}`",
            plan.jobs[0].id,
            output.display()
        )));
    }
    Ok(())
}

/// Submit an array of `tiles` and a merge that waits for it (and for `also_wait`,
/// earlier arrays still running); record both in the plan and print their ids.
fn submit_jobs(plan: &mut Plan, tiles: &[usize], also_wait: &[String], slurm: &SlurmOptions) -> Result<()> {
    let folder = plan.folder();
    let logs = folder.join("logs");
    let list = tiles.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(",");
    let array = sbatch(
        &folder.join("tile.sh"),
        &[
            format!("--array={list}"),
            "--job-name=snell-tile".into(),
            format!("--output={}/tile-%a.log", logs.display()),
            "--open-mode=append".into(),
        ],
        slurm,
    )?;
    plan.jobs.push(Job {
        kind: "tiles".into(),
        id: array.clone(),
        tiles: tiles.to_vec(),
    });
    plan.save()?;
    let mut dependency = format!("afterok:{array}");
    for old in also_wait {
        dependency += &format!(",afterany:{old}");
    }
    let merge = sbatch(
        &folder.join("merge.sh"),
        &[
            format!("--dependency={dependency}"),
            "--kill-on-invalid-dep=yes".into(),
            "--job-name=snell-merge".into(),
            format!("--output={}/merge-%j.log", logs.display()),
        ],
        slurm,
    )?;
    plan.jobs.push(Job {
        kind: "merge".into(),
        id: merge.clone(),
        tiles: Vec::new(),
    });
    plan.save()?;
    super::print_stdout(&format!(
        "submitted {} tiles as job array {array} and their merge as job {merge}\nfarm folder: {}\n",
        tiles.len(),
        folder.display()
    ))
}

/// Each tile's state, by index, and the merge jobs still queued with theirs.
struct States {
    tiles: BTreeMap<usize, String>,
    merges: Vec<(String, String)>,
}

/// Each tile's state: done (its image exists), a Slurm state while queued, failed
/// (submitted, gone, no image) or not submitted.
fn tile_states(plan: &Plan) -> Result<States> {
    let ids: Vec<String> = plan.jobs.iter().map(|j| j.id.clone()).collect();
    let queue = squeue(&ids)?;
    let mut states = BTreeMap::new();
    for t in &plan.tiles {
        let i = t.index;
        let state = if plan.tile_path(i).is_file() {
            "done".to_string()
        } else if let Some((_, _, s)) = queue
            .iter()
            .find(|(job, task, _)| *task == Some(i) && plan.jobs.iter().any(|j| j.kind == "tiles" && &j.id == job))
        {
            s.to_lowercase()
        } else if plan.jobs.iter().any(|j| j.kind == "tiles" && j.tiles.contains(&i)) {
            "failed".to_string()
        } else {
            "not submitted".to_string()
        };
        states.insert(i, state);
    }
    let merges = plan
        .jobs
        .iter()
        .filter(|j| j.kind == "merge")
        .filter_map(|j| {
            queue
                .iter()
                .find(|(job, _, _)| job == &j.id)
                .map(|(_, _, s)| (j.id.clone(), s.to_lowercase()))
        })
        .collect();
    Ok(States { tiles: states, merges })
}

fn status(output: &Path) -> Result<()> {
    let plan = Plan::load(&absolute(output)?).map_err(anyhow::Error::msg)?;
    let States { tiles: states, merges } = tile_states(&plan)?;
    let mut text = String::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for t in &plan.tiles {
        let s = &states[&t.index];
        *counts.entry(s.as_str()).or_default() += 1;
        let [_, y0, _, y1] = t.crop;
        text += &format!(
            "tile {:>3}  rows {y0}–{}  {:>5.1}% of the work  {s}{}\n",
            t.index,
            y1 - 1,
            t.cost * 100.0,
            if s == "failed" {
                format!(" (log: {})", plan.tile_log(t.index).display())
            } else {
                String::new()
            }
        );
    }
    let summary: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
    text += &format!("{} tiles: {}\n", plan.tiles.len(), summary.join(", "));
    if plan.output.is_file() && states.values().all(|s| s == "done") && merges.is_empty() {
        text += &format!("merged: {}\n", plan.output.display());
    } else if let Some((id, s)) = merges.first() {
        text += &format!("merge job {id}: {s}\n");
    } else if states.values().any(|s| s == "failed" || s == "not submitted") {
        text += "some tiles have no image and nothing will make them: run `snell farm resume`\n";
    }
    super::print_stdout(&text)
}

fn resume(a: &ResumeArgs) -> Result<()> {
    let mut plan = Plan::load(&absolute(&a.output)?).map_err(anyhow::Error::msg)?;
    let States { tiles: states, merges } = tile_states(&plan)?;
    let missing: Vec<usize> = states
        .iter()
        .filter(|(_, s)| *s == "failed" || *s == "not submitted")
        .map(|(i, _)| *i)
        .collect();
    if missing.is_empty() && (!merges.is_empty() || plan.output.is_file()) {
        return super::print_stdout("nothing to resume: every tile is done or queued, and so is the merge\n");
    }
    // A merge still waiting on the old array would never run (afterok on a failed
    // task): cancel it; the new merge waits for the old arrays' queued tasks too.
    scancel(&merges.iter().map(|(id, _)| id.clone()).collect::<Vec<_>>())?;
    let queued_arrays: Vec<String> = plan
        .jobs
        .iter()
        .filter(|j| {
            j.kind == "tiles"
                && j.tiles
                    .iter()
                    .any(|t| !["done", "failed", "not submitted"].contains(&states[t].as_str()))
        })
        .map(|j| j.id.clone())
        .collect();
    if missing.is_empty() {
        // Every tile is done or running: only the merge is missing.
        let folder = plan.folder();
        let mut dependency = queued_arrays
            .iter()
            .map(|j| format!("afterany:{j}"))
            .collect::<Vec<_>>()
            .join(",");
        let mut extra = vec![
            "--job-name=snell-merge".to_string(),
            format!("--output={}/merge-%j.log", folder.join("logs").display()),
        ];
        if !dependency.is_empty() {
            dependency = format!("--dependency={dependency}");
            extra.push(dependency);
        }
        let merge = sbatch(&folder.join("merge.sh"), &extra, &a.slurm)?;
        plan.jobs.push(Job {
            kind: "merge".into(),
            id: merge.clone(),
            tiles: Vec::new(),
        });
        plan.save()?;
        return super::print_stdout(&format!("submitted the merge as job {merge}\n"));
    }
    // A failed attempt's log is kept; the retry appends to it (--open-mode=append).
    submit_jobs(&mut plan, &missing, &queued_arrays, &a.slurm)
}

fn merge(output: &Path) -> Result<()> {
    let plan = Plan::load(&absolute(output)?).map_err(anyhow::Error::msg)?;
    let mut crops = Vec::new();
    for t in &plan.tiles {
        let path = plan.tile_path(t.index);
        if !path.is_file() {
            let [_, y0, _, y1] = t.crop;
            bail!(
                "tile {} (rows {y0}–{}) has no image at {}: its render failed or never ran; see its log {} and run `snell farm resume {}`",
                t.index,
                y1 - 1,
                path.display(),
                plan.tile_log(t.index).display(),
                plan.output.display()
            );
        }
        crops.push(path);
    }
    crate::interrupt::install();
    crate::output::merge::merge(&crops, &plan.output, None).map_err(|e| {
        // Name the tile (and its log) behind a file the merge refuses.
        let msg = e.to_string();
        let culprit = plan
            .tiles
            .iter()
            .find(|t| msg.contains(&plan.tile_path(t.index).display().to_string()));
        match culprit {
            Some(t) => anyhow::anyhow!(
                "tile {}: {msg}; see its log {} (remove the tile's image and run `snell farm resume` to render it again)",
                t.index,
                plan.tile_log(t.index).display()
            ),
            None => anyhow::Error::new(e),
        }
    })?;
    eprintln!("merged {} tiles into {}", crops.len(), plan.output.display());
    Ok(())
}

fn tile(a: &TileArgs) -> Result<()> {
    let plan = Plan::load(&absolute(&a.output)?).map_err(anyhow::Error::msg)?;
    let t = plan
        .tiles
        .get(a.index)
        .with_context(|| format!("the plan has {} tiles; there is no tile {}", plan.tiles.len(), a.index))?;
    let mut flags = plan.render_args.clone();
    // Render on the CPUs Slurm gave the task, unless the flags say otherwise.
    if !flags.iter().any(|f| f == "--threads" || f.starts_with("--threads="))
        && let Some(n) = std::env::var("SLURM_CPUS_PER_TASK")
            .ok()
            .filter(|n| n.parse::<u32>().is_ok())
    {
        flags.push(format!("--threads={n}"));
    }
    let args = render_args(&plan.scene, &plan.tile_path(t.index), Some(&t.crop_arg()), &flags)?;
    eprintln!(
        "snell farm: tile {} of {} (crop {}) on {}",
        t.index,
        plan.tiles.len(),
        t.crop_arg(),
        std::env::var("SLURMD_NODENAME").unwrap_or_else(|_| "this machine".into())
    );
    super::render::run(&args, None)
}
