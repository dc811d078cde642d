//! The farm: tile plans, and renders on a real single-node Slurm (slurmctld, slurmd
//! and munge on localhost, started here), merged bit-identical to one process's render.
//! Where Slurm is not installed or cannot start, the Slurm tests say SKIPPED and why.

use crate::common::{data_dir, snell_bin};
use snell::farm::plan::{equal_strips, plan_strips};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Strips cover the image without gaps or overlaps, each has a row, and their costs
/// are as equal as whole rows allow.
#[test]
fn strips_tile_the_frame_and_balance_the_cost() {
    // Expensive rows in the middle, as a glass object gives
    let costs: Vec<f64> = (0..100)
        .map(|y| if (40..50).contains(&y) { 30.0 } else { 1.0 })
        .collect();
    let total: f64 = costs.iter().sum();
    for n in [1, 2, 3, 7, 16, 100, 250] {
        let tiles = plan_strips(&costs, 64, n);
        assert_eq!(tiles.len(), n.min(100));
        let mut y = 0;
        for (i, t) in tiles.iter().enumerate() {
            assert_eq!(t.index, i);
            assert_eq!((t.crop[0], t.crop[2]), (0, 64));
            assert_eq!(t.crop[1], y, "n {n}: tiles meet");
            assert!(t.crop[3] > t.crop[1], "n {n}: every tile has a row");
            y = t.crop[3];
        }
        assert_eq!(y, 100);
        // No tile costs more than its share plus the largest row.
        let worst = tiles.iter().map(|t| t.cost * total).fold(0.0, f64::max);
        assert!(worst <= total / n.min(100) as f64 + 30.0 + 1e-9, "n {n}: {worst}");
    }
    // Against equal heights, the balanced plan's costliest tile is far cheaper.
    let balanced = plan_strips(&costs, 64, 4).iter().map(|t| t.cost).fold(0.0, f64::max);
    let equal = equal_strips(&costs, 64, 4).iter().map(|t| t.cost).fold(0.0, f64::max);
    assert!(balanced < 0.3 && equal > 0.6, "balanced {balanced}, equal {equal}");
}

/// A private Slurm cluster of one node, stopped (and its jobs cancelled) on drop.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    daemons: Vec<Child>,
}

/// A program on PATH, or in /usr/sbin where the daemons live (not always on a user's PATH).
fn which(tool: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/sbin")])
        .map(|d| d.join(tool))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Cluster {
    /// Start munged, slurmctld and slurmd; Err says why not.
    fn start() -> Result<Cluster, String> {
        for tool in ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo"] {
            if which(tool).is_none() {
                return Err(format!(
                    "{tool} is not installed (Debian: apt-get install slurm-wlm munge)"
                ));
            }
        }
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let d = dir.path();
        for sub in ["munge", "state", "spool"] {
            std::fs::create_dir_all(d.join(sub)).map_err(|e| e.to_string())?;
        }
        let key = d.join("munge/munge.key");
        let bytes: Vec<u8> = (0..1024u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
        std::fs::write(&key, bytes).map_err(|e| e.to_string())?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o400)).map_err(|e| e.to_string())?;
            std::fs::set_permissions(d.join("munge"), std::fs::Permissions::from_mode(0o700))
                .map_err(|e| e.to_string())?;
        }
        let socket = d.join("munge/munge.socket");
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let conf = d.join("slurm.conf");
        let s = |p: &str| d.join(p).display().to_string();
        let text = format!(
            "ClusterName=snelltest\nSlurmctldHost=localhost\nSlurmctldPort={}\nSlurmdPort={}\n\
             SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nAuthInfo=socket={}\nCredType=cred/munge\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\nSlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nSchedulerType=sched/backfill\n\
             ReturnToService=2\nMpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\nMailProg=/bin/true\n\
             NodeName=localhost NodeHostname=localhost NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port(),
            socket.display(),
            s("state"),
            s("spool"),
            s("slurmctld.pid"),
            s("slurmd.pid"),
            s("slurmctld.log"),
            s("slurmd.log"),
        );
        std::fs::write(&conf, text).map_err(|e| e.to_string())?;
        let mut cluster = Cluster {
            dir,
            conf: conf.clone(),
            daemons: Vec::new(),
        };
        let d = cluster.dir.path().to_owned();
        let spawn = |cmd: &mut Command| {
            cmd.stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| format!("{cmd:?}: {e}"))
        };
        cluster.daemons.push(spawn(
            Command::new(which("munged").unwrap())
                .args(["-F", "-f"])
                .arg(format!("--socket={}", socket.display()))
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--log-file={}", d.join("munge/munged.log").display()))
                .arg(format!("--pid-file={}", d.join("munge/munged.pid").display()))
                .arg(format!("--seed-file={}", d.join("munge/munged.seed").display())),
        )?);
        std::thread::sleep(Duration::from_millis(300));
        cluster.daemons.push(spawn(
            Command::new(which("slurmctld").unwrap())
                .args(["-D", "-i", "-f"])
                .arg(&conf),
        )?);
        std::thread::sleep(Duration::from_millis(500));
        cluster.daemons.push(spawn(
            Command::new(which("slurmd").unwrap())
                .args(["-D", "-N", "localhost", "-f"])
                .arg(&conf),
        )?);
        // Wait for the node to be idle
        let start = Instant::now();
        loop {
            let out = cluster.command("sinfo").args(["-h", "-o", "%T"]).output();
            if let Ok(o) = &out
                && String::from_utf8_lossy(&o.stdout).trim() == "idle"
            {
                return Ok(cluster);
            }
            if start.elapsed() > Duration::from_secs(60) {
                let log = std::fs::read_to_string(d.join("slurmctld.log")).unwrap_or_default();
                return Err(format!(
                    "the node did not come up within 60 s; slurmctld.log ends:\n{}",
                    log.lines().rev().take(8).collect::<Vec<_>>().join("\n")
                ));
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    /// A command that talks to this cluster.
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn snell(&self, args: &[&str], cwd: &Path) -> std::process::Output {
        self.command(snell_bin())
            .args(args)
            .env("SOURCE_DATE_EPOCH", "1700000000")
            .current_dir(cwd)
            .output()
            .unwrap()
    }

    /// Wait until `f` holds, polling; false after `secs` seconds.
    fn wait(&self, secs: u64, mut f: impl FnMut() -> bool) -> bool {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(secs) {
            if f() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        false
    }

    fn queue_empty(&self) -> bool {
        self.command("squeue")
            .args(["-h"])
            .output()
            .is_ok_and(|o| o.status.success() && o.stdout.is_empty())
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self.command("scancel").args(["--user=root"]).output();
        std::thread::sleep(Duration::from_millis(300));
        for d in self.daemons.iter_mut().rev() {
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The Slurm tests in one: they share one cluster, which takes seconds to start.
#[test]
fn farm_renders_on_slurm_merge_bit_identical_and_resume_after_a_cancel() {
    let cluster = match Cluster::start() {
        Ok(c) => c,
        Err(why) => {
            eprintln!("SKIPPED farm_renders_on_slurm…: Slurm cannot run here: {why}");
            return;
        }
    };
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    let scene = data_dir().join("scenes/prism.toml");
    let scene = scene.to_str().unwrap();
    let flags = [
        "--width",
        "96",
        "--height",
        "64",
        "--spp",
        "2",
        "--aov",
        "Z,N,objectId",
        "--cryptomatte",
    ];

    // The reference: one process
    let whole = w.join("whole.exr");
    let mut args = vec!["render", scene, "-o", whole.to_str().unwrap(), "-q"];
    args.extend(flags);
    let o = cluster.snell(&args, w);
    assert!(o.status.success(), "{}", stderr(&o));
    let reference = std::fs::read(&whole).unwrap();

    // Two tilings on the farm, each merged bit-identical
    for (tiles, split) in [("3", "balanced"), ("5", "equal")] {
        let out = w.join(format!("farm-{tiles}.exr"));
        let mut args = vec!["farm", "submit", scene, "-o", out.to_str().unwrap(), "--tiles", tiles];
        args.extend(["--split", split, "--cpus-per-task", "1"]);
        args.extend(flags);
        let submitted = Instant::now();
        let o = cluster.snell(&args, w);
        assert!(o.status.success(), "submit: {}", stderr(&o));
        assert!(stdout(&o).contains("submitted"), "{}", stdout(&o));
        assert!(
            cluster.wait(180, || out.is_file()),
            "the farm render of {tiles} tiles did not finish; status:\n{}",
            stdout(&cluster.snell(&["farm", "status", out.to_str().unwrap()], w))
        );
        // For docs/farm.md's cost model (printed, not checked: timings are noisy)
        eprintln!(
            "farm: {tiles} tiles of 96 x 64 at spp 2 merged {:.1} s after `farm submit` began",
            submitted.elapsed().as_secs_f64()
        );
        assert!(
            cluster.wait(60, || cluster.queue_empty()),
            "the farm render of {tiles} tiles did not finish; status:\n{}",
            stdout(&cluster.snell(&["farm", "status", out.to_str().unwrap()], w))
        );
        assert!(
            std::fs::read(&out).unwrap() == reference,
            "{tiles} tiles: the merge differs from the whole render"
        );
        let st = stdout(&cluster.snell(&["farm", "status", out.to_str().unwrap()], w));
        assert!(
            st.contains(&format!("{tiles} tiles: {tiles} done")) && st.contains("merged:"),
            "{st}"
        );
    }

    // A cancelled tile: the merge cannot run; resume renders just that tile, same bits
    // Slow enough (about 2 s a tile on one core) that tile 1 is seen running and
    // is cancelled before it ends: at spp 64 a tile took 0.13 s, and once the
    // renderer got faster it sometimes finished between two polls.
    let slow = [
        "--width",
        "96",
        "--height",
        "64",
        "--spp",
        "1024",
        "--aov",
        "Z,N,objectId",
        "--cryptomatte",
    ];
    // The cancel races the tile: on a loaded machine (the other tests run beside
    // this one) the tile can end between the poll that saw it running and the
    // cancel. Then every tile is done and there is nothing to test: submit again.
    let mut cancelled = None;
    for attempt in 0..3 {
        let out = w.join(format!("cancel-{attempt}.exr"));
        let mut args = vec![
            "farm",
            "submit",
            scene,
            "-o",
            out.to_str().unwrap(),
            "--tiles",
            "3",
            "--cpus-per-task",
            "1",
        ];
        args.extend(slow);
        let o = cluster.snell(&args, w);
        assert!(o.status.success(), "submit: {}", stderr(&o));
        let array = stdout(&o)
            .split("job array ")
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .unwrap()
            .to_owned();
        let task = format!("{array}_1");
        assert!(
            cluster.wait(120, || {
                cluster
                    .command("squeue")
                    .args(["-h", "-r", "-j", &task, "-o", "%T"])
                    .output()
                    .is_ok_and(|o| stdout(&o).trim() == "RUNNING")
            }),
            "tile 1 never ran"
        );
        let _ = cluster.command("scancel").arg(&task).output();
        assert!(
            cluster.wait(180, || cluster.queue_empty()),
            "the other jobs did not end"
        );
        let st = stdout(&cluster.snell(&["farm", "status", out.to_str().unwrap()], w));
        if !st.contains("failed") {
            eprintln!("attempt {attempt}: tile 1 ended before its cancel; submitting again:\n{st}");
            continue;
        }
        assert!(!out.exists(), "no merge after a cancelled tile");
        assert!(st.contains("tile-1.log"), "{st}");
        cancelled = Some(out);
        break;
    }
    let out = cancelled.expect("tile 1 ended before its cancel in all 3 attempts");
    // The merge, run by hand, refuses and names the tile and its log.
    let m = cluster.snell(&["farm", "merge", out.to_str().unwrap()], w);
    assert_eq!(m.status.code(), Some(2), "{}", stderr(&m));
    assert!(
        stderr(&m).contains("tile 1 (rows") && stderr(&m).contains("logs/tile-1.log"),
        "{}",
        stderr(&m)
    );
    let o = cluster.snell(&["farm", "resume", out.to_str().unwrap()], w);
    assert!(o.status.success(), "resume: {}", stderr(&o));
    assert!(stdout(&o).contains("submitted 1 tiles"), "{}", stdout(&o));
    assert!(
        cluster.wait(240, || out.is_file() && cluster.queue_empty()),
        "resume did not finish"
    );
    // Same bits as one process rendering the same flags
    let whole = w.join("whole-slow.exr");
    let mut args = vec!["render", scene, "-o", whole.to_str().unwrap(), "-q"];
    args.extend(slow);
    assert!(cluster.snell(&args, w).status.success());
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap(),
        "resumed frame differs"
    );

    // A tile whose image is broken: the merge refuses, naming the tile and its log.
    let plan = snell::farm::Plan::load(&out).unwrap();
    std::fs::write(plan.tile_path(2), "not an image").unwrap();
    let m = cluster.snell(&["farm", "merge", out.to_str().unwrap()], w);
    assert_eq!(m.status.code(), Some(2));
    assert!(
        stderr(&m).contains("tile 2:") && stderr(&m).contains("logs/tile-2.log"),
        "{}",
        stderr(&m)
    );
}

/// Without sbatch, submit fails, says why, and leaves no farm folder behind.
#[test]
fn a_submit_that_reaches_no_slurm_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.exr");
    let o = Command::new(snell_bin())
        .args(["farm", "submit", data_dir().join("scenes/room.toml").to_str().unwrap()])
        .args([
            "-o",
            out.to_str().unwrap(),
            "--tiles",
            "2",
            "--width",
            "16",
            "--height",
            "8",
        ])
        .env("PATH", dir.path()) // no sbatch here
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot run sbatch") && err.contains("nothing was submitted"),
        "{err}"
    );
    assert!(
        !snell::farm::Plan::folder_of(&out).exists(),
        "the farm folder was left behind"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
