//! Talking to Slurm: `sbatch` to submit, `squeue` to see what runs, `scancel`.

use std::process::Command;

/// Options passed through to every `sbatch`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SlurmOptions {
    /// Slurm partition (sbatch --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each job (sbatch --time), for example 2:00:00.
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// CPUs per tile job (sbatch --cpus-per-task); each tile renders on that many threads.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub cpus_per_task: Option<u32>,
    /// Memory per job (sbatch --mem), for example 4G.
    #[arg(long, value_name = "SIZE")]
    pub mem: Option<String>,
    /// Any other sbatch argument, as one word (repeatable): --sbatch-arg=--qos=low.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
}

impl SlurmOptions {
    fn args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(p) = &self.partition {
            a.push(format!("--partition={p}"));
        }
        if let Some(t) = &self.time {
            a.push(format!("--time={t}"));
        }
        if let Some(c) = self.cpus_per_task {
            a.push(format!("--cpus-per-task={c}"));
        }
        if let Some(m) = &self.mem {
            a.push(format!("--mem={m}"));
        }
        a.extend(self.sbatch_args.iter().cloned());
        a
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error("cannot run {tool} ({source}); is Slurm installed and on PATH here?")]
    Missing {
        tool: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{tool} failed ({status}): {stderr}")]
    Failed {
        tool: &'static str,
        status: String,
        stderr: String,
    },
}

fn run(tool: &'static str, args: &[String]) -> Result<String, SlurmError> {
    let out = Command::new(tool)
        .args(args)
        .output()
        .map_err(|source| SlurmError::Missing { tool, source })?;
    if !out.status.success() {
        return Err(SlurmError::Failed {
            tool,
            status: out.status.to_string(),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_owned(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Submit `script` with `sbatch --parsable`, returning the job id.
pub fn sbatch(script: &std::path::Path, extra: &[String], options: &SlurmOptions) -> Result<String, SlurmError> {
    let mut args = vec!["--parsable".to_string()];
    args.extend(options.args());
    args.extend(extra.iter().cloned());
    args.push(script.display().to_string());
    let out = run("sbatch", &args)?;
    // --parsable prints "id" or "id;cluster"
    Ok(out.trim().split(';').next().unwrap_or("").to_owned())
}

/// What squeue says of the given jobs: (job id, array task or None, state) per line.
pub fn squeue(jobs: &[String]) -> Result<Vec<(String, Option<usize>, String)>, SlurmError> {
    if jobs.is_empty() {
        return Ok(Vec::new());
    }
    let out = run(
        "squeue",
        &[
            "-h".into(),
            "-r".into(),
            "-j".into(),
            jobs.join(","),
            "-o".into(),
            "%i %T".into(),
        ],
    )
    .or_else(|e| match e {
        // squeue fails on ids it no longer knows; then nothing of them is queued.
        SlurmError::Failed { .. } => Ok(String::new()),
        e => Err(e),
    })?;
    Ok(out
        .lines()
        .filter_map(|l| {
            let (id, state) = l.trim().split_once(' ')?;
            let (job, task) = match id.split_once('_') {
                Some((j, t)) => (j.to_owned(), t.parse().ok()),
                None => (id.to_owned(), None),
            };
            Some((job, task, state.to_owned()))
        })
        .collect())
}

/// Cancel jobs (ids, or `id_task`); jobs already gone are not an error.
pub fn scancel(jobs: &[String]) -> Result<(), SlurmError> {
    if jobs.is_empty() {
        return Ok(());
    }
    let _ = run("scancel", jobs);
    Ok(())
}
