//! `imp sweep --engine slurm` against a real single-node Slurm cluster started here: munged,
//! slurmctld and slurmd on localhost with a generated slurm.conf (proctrack/linuxproc,
//! task/none, no accounting). Eight runs as an array of four shards must give the local
//! engine's runs.csv row for row (wall times and host names left out). Without the Slurm and
//! MUNGE programs (scripts/system-deps.sh installs them) the test says so and skips.

#[path = "support/robots.rs"]
mod robots;

use imp::sweep::row::{self, CIRCUMSTANCES, Row};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const SCRIPT: &str = "tests/fixtures/sweep_press.imp";
const FLAGS: [&str; 8] = [
    "--grid",
    "table_z=0.15 m, 0.2 m",
    "--vary",
    "k_press ~ uniform(500 N/m, 1500 N/m)",
    "--runs",
    "4",
    "--seed",
    "9",
];

fn which(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/sbin")])
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn text(cmd: &str, args: &[&str]) -> String {
    Command::new(cmd)
        .args(args)
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

/// The daemons this test started, stopped (by their ids) when it ends.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<Child>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for d in self.daemons.iter_mut().rev() {
            let _ = d.kill();
            let _ = d.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Cluster {
    /// Starts munged, slurmctld and slurmd; `None` (with the reason) when the programs are
    /// not installed.
    fn start() -> Result<Cluster, String> {
        let progs: Vec<PathBuf> = ["munged", "slurmctld", "slurmd", "sbatch", "sinfo"]
            .iter()
            .map(|p| which(p).ok_or(format!("`{p}` is not installed")))
            .collect::<Result<_, _>>()?;
        let dir = std::env::temp_dir().join(format!("imp-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for d in ["state", "spool"] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        let key = dir.join("munge.key");
        let mut key_bytes = vec![0u8; 1024];
        {
            use std::io::Read;
            let mut f = std::fs::File::open("/dev/urandom").unwrap();
            f.read_exact(&mut key_bytes).unwrap();
        }
        std::fs::write(&key, key_bytes).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        let host = text("hostname", &["-s"]);
        let user = text("id", &["-un"]);
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let d = dir.display();
        let conf = dir.join("slurm.conf");
        std::fs::write(
            &conf,
            format!(
                "ClusterName=imptest\nSlurmctldHost={host}(127.0.0.1)\nSlurmUser={user}\nSlurmdUser={user}\n\
                 SlurmctldPort={}\nSlurmdPort={}\nAuthType=auth/munge\nAuthInfo=socket={d}/munge.socket\n\
                 CredType=cred/munge\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
                 SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
                 SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
                 ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nJobAcctGatherType=jobacct_gather/none\n\
                 AccountingStorageType=accounting_storage/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
                 MpiDefault=none\nReturnToService=2\nNodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
                 PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
                free_port(),
                free_port()
            ),
        )
        .unwrap();
        let mut cluster = Cluster {
            dir: dir.clone(),
            conf: conf.clone(),
            daemons: Vec::new(),
        };
        let spawn = |prog: &Path, args: Vec<String>, log: &str| {
            Command::new(prog)
                .args(args)
                .stdout(std::fs::File::create(dir.join(log)).unwrap())
                .stderr(Stdio::from(
                    std::fs::File::create(dir.join(format!("{log}.err"))).unwrap(),
                ))
                .spawn()
                .map_err(|e| format!("cannot start {}: {e}", prog.display()))
        };
        let munged = vec![
            "-F".into(),
            "-f".into(),
            format!("--socket={d}/munge.socket"),
            format!("--key-file={d}/munge.key"),
            format!("--pid-file={d}/munged.pid"),
            format!("--log-file={d}/munged.log"),
            format!("--seed-file={d}/munged.seed"),
        ];
        cluster
            .daemons
            .push(spawn(&progs[0], munged, "munged.out")?);
        wait_for(
            || dir.join("munge.socket").exists(),
            "munged's socket",
            &dir,
        )?;
        let c = conf.display().to_string();
        cluster.daemons.push(spawn(
            &progs[1],
            vec!["-D".into(), "-f".into(), c.clone()],
            "slurmctld.out",
        )?);
        std::thread::sleep(Duration::from_millis(500));
        cluster.daemons.push(spawn(
            &progs[2],
            vec!["-D".into(), "-f".into(), c],
            "slurmd.out",
        )?);
        let sinfo = progs[4].clone();
        wait_for(
            || {
                Command::new(&sinfo)
                    .args(["-h", "-o", "%t"])
                    .env("SLURM_CONF", &conf)
                    .output()
                    .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
            },
            "the node to be idle",
            &dir,
        )?;
        Ok(cluster)
    }
}

fn wait_for(mut ok: impl FnMut() -> bool, what: &str, dir: &Path) -> Result<(), String> {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(30) {
        if ok() {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let logs: String = [
        "munged.log",
        "slurmctld.log",
        "slurmd.log",
        "slurmctld.out.err",
        "slurmd.out.err",
    ]
    .iter()
    .map(|f| {
        format!(
            "--- {f}\n{}\n",
            std::fs::read_to_string(dir.join(f)).unwrap_or_default()
        )
    })
    .collect();
    Err(format!("timed out waiting for {what}\n{logs}"))
}

fn imp(args: &[&str], conf: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c).current_dir(ROOT).args(args);
    if let Some(conf) = conf {
        c.env("SLURM_CONF", conf);
    }
    c.output().expect("imp runs")
}

fn figures(path: &Path) -> Vec<Row> {
    let (_, rows) = row::read(path).unwrap();
    rows.into_iter()
        .map(|mut r| {
            for c in CIRCUMSTANCES {
                r.fields.remove(c);
            }
            r
        })
        .collect()
}

#[test]
fn a_job_array_of_four_shards_gives_the_local_rows() {
    let cluster = match Cluster::start() {
        Ok(c) => c,
        Err(why) if why.ends_with("is not installed") => {
            eprintln!(
                "SKIPPED: no Slurm here ({why}); `bash scripts/system-deps.sh` installs slurm-wlm and munge"
            );
            return;
        }
        Err(why) => panic!("the Slurm cluster did not start: {why}"),
    };
    let local = cluster.dir.join("local");
    let slurm = cluster.dir.join("slurm");
    let run = |out: &Path, extra: &[&str]| {
        let mut a = vec!["sweep", SCRIPT, "--out", out.to_str().unwrap(), "--quiet"];
        a.extend(FLAGS);
        a.extend(extra);
        let o = imp(&a, Some(&cluster.conf));
        assert!(
            o.status.success(),
            "{a:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        o
    };
    run(&local, &["--jobs", "2"]);
    let t0 = Instant::now();
    run(
        &slurm,
        &["--engine", "slurm", "--shards", "4", "--array-max", "2"],
    );
    eprintln!("the job array took {:.1} s", t0.elapsed().as_secs_f64());
    let a = figures(&local.join("runs.csv"));
    let b = figures(&slurm.join("runs.csv"));
    assert_eq!(a.len(), 8);
    assert_eq!(a, b);
    let script = std::fs::read_to_string(slurm.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3%2"), "{script}");
    assert!(
        script.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\""),
        "{script}"
    );
    for i in 0..4 {
        assert!(slurm.join(format!("shards/shard-{i}.done")).exists());
        let (_, rows) = row::read(&slurm.join(format!("shards/shard-{i}.csv"))).unwrap();
        assert_eq!(rows.len(), 2, "shard {i}");
        assert!(rows.iter().all(|r| r.index().unwrap() % 4 == i));
    }
    // --collect merges the same rows again.
    std::fs::remove_file(slurm.join("runs.csv")).unwrap();
    let o = imp(
        &["sweep", "--collect", slurm.to_str().unwrap()],
        Some(&cluster.conf),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(figures(&slurm.join("runs.csv")), a);

    // An array cancelled halfway keeps its finished shards, and --resume continues.
    let cut = cluster.dir.join("cancelled");
    let o = run(
        &cut,
        &[
            "--engine",
            "slurm",
            "--shards",
            "4",
            "--array-max",
            "1",
            "--no-wait",
        ],
    );
    let job = String::from_utf8_lossy(&o.stdout).trim().to_string();
    assert!(job.parse::<u64>().is_ok(), "job id {job:?}");
    let first = cut.join("shards/shard-0.done");
    wait_for(|| first.exists(), "the first shard", &cluster.dir).unwrap();
    let scancel = Command::new(which("scancel").unwrap())
        .arg(&job)
        .env("SLURM_CONF", &cluster.conf)
        .status()
        .unwrap();
    assert!(scancel.success());
    let squeue = which("squeue").unwrap();
    wait_for(
        || {
            Command::new(&squeue)
                .args(["-h", "-j", &job])
                .env("SLURM_CONF", &cluster.conf)
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim().is_empty())
        },
        "the cancelled job to leave the queue",
        &cluster.dir,
    )
    .unwrap();
    let o = imp(
        &["sweep", "--collect", cut.to_str().unwrap()],
        Some(&cluster.conf),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    // The message names the shards without a done file (miette may wrap it).
    let flat = err
        .replace('│', " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        flat.contains("imp::sweep-slurm")
            && flat.contains(&format!("shard 3 (array task {job}_3: CANCELLED)")),
        "{err}"
    );
    let kept = figures(&cut.join("runs.csv"));
    assert!((2..8).contains(&kept.len()), "{} rows kept", kept.len());
    assert!(kept.iter().all(|r| a.contains(r)));
    run(&cut, &["--engine", "slurm", "--shards", "2", "--resume"]);
    assert_eq!(figures(&cut.join("runs.csv")), a);
    drop(cluster);
}

#[test]
fn without_sbatch_the_slurm_engine_says_so() {
    let out = std::env::temp_dir().join(format!("imp-no-sbatch-{}", std::process::id()));
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c)
        .current_dir(ROOT)
        .env("PATH", "/nonexistent")
        .args([
            "sweep",
            SCRIPT,
            "--engine",
            "slurm",
            "--out",
            out.to_str().unwrap(),
        ]);
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("imp::sweep-no-sbatch") && err.contains("sbatch"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written without sbatch");
}
