//! A real one-node Slurm cluster on this machine, for tests that submit batch jobs
//! (`vestib batch slurm` calls `sbatch` from PATH with the environment it inherits).
//!
//! [`Cluster::start`] makes a fresh temporary directory with its own MUNGE key and
//! `munged` socket, a generated `slurm.conf` (one node: this host at 127.0.0.1, with the
//! CPUs this process may use; free ports of its own; state, spool, pid and log files in
//! the directory), then starts `munged`, `slurmctld` and `slurmd` in the foreground as
//! children of the test and waits until the node is idle. A child that runs Slurm's
//! clients with [`Cluster::env`] (`SLURM_CONF`, whose `AuthInfo` names the socket) talks
//! to this cluster only, so tests running in parallel threads each have their own.
//! Dropping the cluster (also while a test panics) cancels its jobs, stops the daemons
//! (SIGTERM, then SIGKILL) and kills any process left carrying its environment.
//!
//! There is no accounting database: final job states come from `scontrol show job`,
//! which keeps finished jobs for `MinJobAge` = 1 h (longer than any test), with the
//! `jobcomp/filetxt` log (`log/jobcomp.txt`) as the record once a job is purged.
//!
//! Slurm's daemons need root (slurmd runs jobs as the submitting user). Without the
//! binaries or root, [`Cluster::start`] prints that the test is skipped and returns
//! `None`, or panics when `VESTIB_REQUIRE_SLURM=1` (set by `.ci/run`).
//!
//! The smoke tests: a throttled job array and a job depending on it, the cancelling of
//! one array task, two clusters side by side, and a panicking test leaving nothing
//! running.

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::OsStr;
use std::io::{Read, Write};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::thread::sleep;
use std::time::{Duration, Instant};

/// The marker every daemon of a cluster carries in its environment (with the cluster's
/// directory as value); with `SLURM_CONF=<its conf>`, which its jobs inherit from the
/// submitter, it finds what is left running when the cluster is dropped.
const MARKER: &str = "VESTIB_SLURM_CLUSTER";

/// How long the daemons get to come up and report the node idle.
const START_TIMEOUT: Duration = Duration::from_secs(45);

/// A job's (or array task's) end as `scontrol show job` reports it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JobEnd {
    /// `COMPLETED`, `FAILED`, `CANCELLED`, `TIMEOUT`, `NODE_FAIL`, `OUT_OF_MEMORY`, ...
    pub state: String,
    /// The batch script's exit code (the first half of `ExitCode=N:S`).
    pub exit_code: i32,
    /// The signal that ended it, 0 if none (the second half of `ExitCode=N:S`).
    pub signal: i32,
}

struct Daemon {
    name: &'static str,
    child: Child,
}

/// A running one-node Slurm cluster in its own temporary directory.
pub struct Cluster {
    name: String,
    node: String,
    cpus: usize,
    conf: PathBuf,
    /// munged, slurmctld, slurmd, in the order they were started.
    daemons: Vec<Daemon>,
    dir: tempfile::TempDir,
}

/// Why one attempt to start a cluster failed.
struct StartError {
    message: String,
    /// A port taken between choosing and binding it: worth another attempt.
    port_clash: bool,
}

impl Cluster {
    /// Starts a cluster, or `None` (after printing why the test is skipped) when Slurm
    /// and MUNGE are not installed or this is not root; under `VESTIB_REQUIRE_SLURM=1`
    /// that is a failure instead. Panics, with the daemons' log tails, if the cluster
    /// does not come up.
    pub fn start() -> Option<Cluster> {
        let test = std::thread::current()
            .name()
            .unwrap_or("slurm_cluster")
            .to_string();
        let missing: Vec<&str> = [
            "slurmctld",
            "slurmd",
            "munged",
            "sbatch",
            "squeue",
            "scontrol",
            "scancel",
        ]
        .into_iter()
        .filter(|b| find_binary(b).is_none())
        .collect();
        let require = std::env::var("VESTIB_REQUIRE_SLURM").is_ok_and(|v| v == "1");
        if !missing.is_empty() {
            let missing = missing.join(", ");
            assert!(
                !require,
                "{test}: Slurm is not installed (no {missing}) and VESTIB_REQUIRE_SLURM=1"
            );
            eprintln!("{test}: skipped: Slurm (slurmctld/slurmd/munged/sbatch) not installed");
            return None;
        }
        if !is_root() {
            assert!(
                !require,
                "{test}: the Slurm test cluster needs root and VESTIB_REQUIRE_SLURM=1"
            );
            eprintln!("{test}: skipped: the Slurm test cluster needs root (slurmd runs its jobs)");
            return None;
        }
        let mut attempt = 1;
        loop {
            match Cluster::try_start() {
                Ok(c) => return Some(c),
                Err(e) if e.port_clash && attempt < 3 => attempt += 1,
                Err(e) => panic!(
                    "{test}: the Slurm test cluster did not start: {}",
                    e.message
                ),
            }
        }
    }

    fn try_start() -> Result<Cluster, StartError> {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir = tempfile::Builder::new()
            .prefix("vestib-slurm-")
            .tempdir()
            .expect("temporary directory for the Slurm cluster");
        let d = dir.path().to_path_buf();
        // munged warns unless every directory up to its socket is searchable by all.
        set_mode(&d, 0o755);
        for sub in ["munge", "state", "spool", "log", "run"] {
            std::fs::create_dir(d.join(sub)).unwrap();
            set_mode(&d.join(sub), 0o755);
        }
        let key = d.join("munge/munge.key");
        write_munge_key(&key);
        let socket = d.join("munge/munge.socket");

        let node = short_hostname();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let [ctld_port, slurmd_port] = free_ports();
        let name = format!("vestib{}x{n}", std::process::id());
        let conf = d.join("slurm.conf");
        std::fs::write(d.join("plugstack.conf"), "").unwrap();
        let text = slurm_conf(&SlurmConf {
            dir: &d,
            name: &name,
            node: &node,
            cpus,
            real_memory_mb: real_memory_mb(),
            ctld_port,
            slurmd_port,
            socket: &socket,
        });
        std::fs::write(&conf, text).unwrap();

        let mut cluster = Cluster {
            name,
            node,
            cpus,
            conf,
            daemons: Vec::new(),
            dir,
        };
        // From here on a failure drops `cluster`, which stops whatever was started.
        cluster.spawn(
            "munged",
            &[
                "--foreground".into(),
                "--force".into(),
                format!("--socket={}", socket.display()),
                format!("--key-file={}", key.display()),
                format!("--pid-file={}", d.join("run/munged.pid").display()),
                format!("--log-file={}", d.join("log/munged.log").display()),
                format!("--seed-file={}", d.join("munge/munged.seed").display()),
            ],
        );
        cluster.wait_for("munged's socket", |_| socket.exists())?;
        let conf = cluster.conf.display().to_string();
        cluster.spawn(
            "slurmctld",
            &["-D".into(), "-i".into(), "-f".into(), conf.clone()],
        );
        let node = cluster.node.clone();
        cluster.spawn(
            "slurmd",
            &["-D".into(), "-f".into(), conf, "-N".into(), node],
        );
        cluster.wait_for("the node to be idle", |c| {
            let o = c.run("scontrol", ["show", "node", "-o", &c.node]);
            o.status.success() && field(&text_of(&o.stdout), "State") == Some("IDLE")
        })?;
        Ok(cluster)
    }

    fn spawn(&mut self, name: &'static str, args: &[String]) {
        let bin = find_binary(name).expect("checked in start");
        let out = |suffix: &str| {
            std::fs::File::create(self.dir.path().join(format!("log/{name}.{suffix}"))).unwrap()
        };
        let child = self
            .command(bin)
            .args(args)
            .env(MARKER, self.dir.path())
            .stdin(Stdio::null())
            .stdout(out("stdout"))
            .stderr(out("stderr"))
            .spawn()
            .unwrap_or_else(|e| panic!("start {name}: {e}"));
        self.daemons.push(Daemon { name, child });
    }

    /// Polls `ready` until it holds; fails if a daemon exits or after [`START_TIMEOUT`].
    fn wait_for(&mut self, what: &str, ready: impl Fn(&Cluster) -> bool) -> Result<(), StartError> {
        let t0 = Instant::now();
        loop {
            let exited = self
                .daemons
                .iter_mut()
                .find_map(|d| Some((d.name, d.child.try_wait().ok()??)));
            if let Some((name, status)) = exited {
                let logs = self.logs();
                return Err(StartError {
                    message: format!("{name} exited ({status}) while waiting for {what}\n{logs}"),
                    port_clash: logs.contains("Address already in use"),
                });
            }
            if ready(self) {
                return Ok(());
            }
            if t0.elapsed() > START_TIMEOUT {
                return Err(StartError {
                    message: format!(
                        "no {what} after {} s\n{}",
                        START_TIMEOUT.as_secs(),
                        self.logs()
                    ),
                    port_clash: false,
                });
            }
            sleep(Duration::from_millis(100));
        }
    }

    /// What a child process needs in its environment for plain `sbatch`, `squeue`,
    /// `scontrol` and `scancel` to use this cluster: `SLURM_CONF` (the conf names the
    /// MUNGE socket). Variables a surrounding Slurm job may have set (`SLURM_*`,
    /// `SBATCH_*`, ...) are best removed; [`Cluster::command`] does.
    pub fn env(&self) -> Vec<(String, String)> {
        vec![("SLURM_CONF".into(), self.conf.display().to_string())]
    }

    /// A command for `program` with [`Cluster::env`], and without the Slurm variables
    /// the test process may have inherited from a Slurm job of its own.
    pub fn command(&self, program: impl AsRef<OsStr>) -> Command {
        let mut cmd = Command::new(program);
        for (k, _) in std::env::vars_os() {
            let k = k.to_string_lossy();
            if [
                "SLURM_", "SBATCH_", "SALLOC_", "SRUN_", "SQUEUE_", "SINFO_", "SCANCEL_",
            ]
            .iter()
            .any(|p| k.starts_with(p))
            {
                cmd.env_remove(&*k);
            }
        }
        cmd.envs(self.env());
        cmd
    }

    /// Runs `cmd ARGS` against this cluster and returns its output.
    pub fn run<I, S>(&self, cmd: &str, args: I) -> Output
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        self.command(cmd)
            .args(args)
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("run {cmd}: {e}"))
    }

    /// `sbatch --parsable ARGS`: the job id (of an array, the array's job id); panics
    /// with sbatch's stderr if it fails.
    pub fn sbatch<I, S>(&self, args: I) -> u64
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        let args: Vec<S> = args.into_iter().collect();
        let o = self.run(
            "sbatch",
            std::iter::once(OsStr::new("--parsable")).chain(args.iter().map(AsRef::as_ref)),
        );
        let out = text_of(&o.stdout);
        let id = out.trim().split(';').next().and_then(|s| s.parse().ok());
        match id {
            Some(id) if o.status.success() => id,
            _ => panic!(
                "sbatch {:?} failed ({}): {out}{}",
                args.iter().map(AsRef::as_ref).collect::<Vec<_>>(),
                o.status,
                text_of(&o.stderr)
            ),
        }
    }

    /// Waits until every job in `jobs` (and every task of those that are arrays) has
    /// finished, and returns each one's end, keyed `"<job id>"` for a plain job and
    /// `"<array job id>_<task id>"` for an array task. Polls `scontrol show job`; panics
    /// with the queue and the daemons' log tails after `timeout`.
    pub fn wait_done(&self, jobs: &[u64], timeout: Duration) -> BTreeMap<String, JobEnd> {
        let t0 = Instant::now();
        loop {
            let mut ends = BTreeMap::new();
            let mut unfinished = Vec::new();
            for &job in jobs {
                for r in self.job_records(job) {
                    match r.end {
                        Some(end) => {
                            ends.insert(r.key, end);
                        }
                        None => unfinished.push(format!("{} {}", r.key, r.state)),
                    }
                }
            }
            if unfinished.is_empty() {
                return ends;
            }
            if t0.elapsed() > timeout {
                let q = self.run("squeue", ["-a", "-o", "%i %T %r %M %N"]);
                panic!(
                    "jobs {jobs:?} not finished after {} s: {unfinished:?}\nsqueue:\n{}{}\n{}",
                    timeout.as_secs(),
                    text_of(&q.stdout),
                    text_of(&q.stderr),
                    self.logs()
                );
            }
            sleep(Duration::from_millis(200));
        }
    }

    /// `scancel JOB`, where `job` is a job id or an array task (`"123_4"`); panics with
    /// scancel's stderr if it fails.
    pub fn cancel(&self, job: impl std::fmt::Display) {
        let job = job.to_string();
        let o = self.run("scancel", [&job]);
        assert!(
            o.status.success(),
            "scancel {job} failed ({}): {}",
            o.status,
            text_of(&o.stderr)
        );
    }

    /// The CPUs the node has (those this process may use).
    pub fn cpus(&self) -> usize {
        self.cpus
    }

    /// The cluster's temporary directory (removed on drop): a place for jobs' files.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// The generated `slurm.conf`.
    pub fn conf(&self) -> &Path {
        &self.conf
    }

    /// The last lines of the daemons' logs, for failure messages.
    pub fn logs(&self) -> String {
        let mut s = String::new();
        for f in [
            "munged.log",
            "munged.stderr",
            "slurmctld.log",
            "slurmctld.stderr",
            "slurmd.log",
            "slurmd.stderr",
        ] {
            let text =
                std::fs::read_to_string(self.dir.path().join("log").join(f)).unwrap_or_default();
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                continue;
            }
            s += &format!("--- {f} (last lines)\n");
            for l in &lines[lines.len().saturating_sub(25)..] {
                s += l;
                s.push('\n');
            }
        }
        s
    }

    /// The records `scontrol show job` has for `job` (an array: one per task, pending
    /// tasks as one), or the jobcomp log's once slurmctld has purged it.
    fn job_records(&self, job: u64) -> Vec<JobRecord> {
        let o = self.run("scontrol", ["show", "job", "-o", &job.to_string()]);
        if o.status.success() {
            return text_of(&o.stdout)
                .lines()
                .filter(|l| l.contains("JobId="))
                .map(JobRecord::parse)
                .collect();
        }
        let err = text_of(&o.stderr);
        assert!(
            err.contains("Invalid job id"),
            "scontrol show job {job} failed ({}): {err}",
            o.status
        );
        let comp =
            std::fs::read_to_string(self.dir.path().join("log/jobcomp.txt")).unwrap_or_default();
        let records: Vec<JobRecord> = comp
            .lines()
            .filter(|l| {
                let id = job.to_string();
                field(l, "JobId") == Some(&id) || field(l, "ArrayJobId") == Some(&id)
            })
            .map(JobRecord::parse)
            .collect();
        assert!(!records.is_empty(), "job {job} is unknown to this cluster");
        records
    }

    /// Cancels every job of the cluster and waits (briefly) for the queue to empty.
    fn cancel_all(&self) {
        let q = self.run("squeue", ["-h", "-a", "-o", "%A"]);
        let ids: BTreeSet<String> = text_of(&q.stdout)
            .split_whitespace()
            .map(String::from)
            .collect();
        if !q.status.success() || ids.is_empty() {
            return;
        }
        self.run("scancel", &ids);
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(10) {
            let q = self.run("squeue", ["-h", "-a", "-o", "%A"]);
            if !q.status.success() || q.stdout.iter().all(u8::is_ascii_whitespace) {
                return;
            }
            sleep(Duration::from_millis(200));
        }
    }

    /// Processes other than this one carrying the cluster's marker or `SLURM_CONF`.
    fn leftover_processes(&self) -> Vec<i32> {
        let marker = format!("{MARKER}={}", self.dir.path().display());
        let conf = format!("SLURM_CONF={}", self.conf.display());
        processes_with_env(&[marker.as_bytes(), conf.as_bytes()])
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let ctld_up = self
            .daemons
            .iter_mut()
            .any(|d| d.name == "slurmctld" && matches!(d.child.try_wait(), Ok(None)));
        if ctld_up {
            self.cancel_all();
        }
        for d in self.daemons.iter_mut().rev() {
            stop(&mut d.child);
        }
        for pid in self.leftover_processes() {
            // SAFETY: kill(2) with a pid read from /proc and a valid signal.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}

/// SIGTERM, up to 10 s to exit, then SIGKILL; reaps the child.
fn stop(child: &mut Child) {
    if matches!(child.try_wait(), Ok(Some(_))) {
        return;
    }
    // SAFETY: kill(2) on our own child, which is not yet reaped (so the pid is its).
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        if matches!(child.try_wait(), Ok(Some(_))) {
            return;
        }
        sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// Live processes (not this one, not zombies) whose environment has one of `entries`.
fn processes_with_env(entries: &[&[u8]]) -> Vec<i32> {
    let me = std::process::id() as i32;
    let mut found = Vec::new();
    let Ok(proc_dir) = std::fs::read_dir("/proc") else {
        return found;
    };
    for e in proc_dir.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<i32>().ok()) else {
            continue;
        };
        if pid == me {
            continue;
        }
        let mut env = Vec::new();
        let readable =
            std::fs::File::open(e.path().join("environ")).and_then(|mut f| f.read_to_end(&mut env));
        if readable.is_err() || !env.split(|&b| b == 0).any(|v| entries.contains(&v)) {
            continue;
        }
        let stat = std::fs::read_to_string(e.path().join("stat")).unwrap_or_default();
        let state = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next());
        if state.is_some_and(|s| s != "Z" && s != "X") {
            found.push(pid);
        }
    }
    found
}

/// One job or array task (or pending array tasks) in `scontrol show job -o` or the
/// jobcomp log.
struct JobRecord {
    key: String,
    state: String,
    /// `Some` once it has finished.
    end: Option<JobEnd>,
}

impl JobRecord {
    fn parse(line: &str) -> JobRecord {
        let job = field(line, "JobId").unwrap_or("?");
        let key = match (field(line, "ArrayJobId"), field(line, "ArrayTaskId")) {
            (Some(a), Some(t)) => format!("{a}_{t}"),
            _ => job.to_string(),
        };
        let state = field(line, "JobState").unwrap_or("?").to_string();
        const ENDED: [&str; 9] = [
            "COMPLETED",
            "FAILED",
            "CANCELLED",
            "TIMEOUT",
            "NODE_FAIL",
            "PREEMPTED",
            "OUT_OF_MEMORY",
            "BOOT_FAIL",
            "DEADLINE",
        ];
        // A pending array's task range ("2-5%2") is not one task that ended.
        let one = field(line, "ArrayTaskId").is_none_or(|t| t.parse::<u64>().is_ok());
        let end = (one && ENDED.contains(&state.as_str())).then(|| {
            let (code, signal) = field(line, "ExitCode")
                .and_then(|c| c.split_once(':'))
                .map_or((-1, -1), |(c, s)| {
                    (c.parse().unwrap_or(-1), s.parse().unwrap_or(-1))
                });
            JobEnd {
                state: state.clone(),
                exit_code: code,
                signal,
            }
        });
        JobRecord { key, state, end }
    }
}

/// The value of `key=value` among a line's space-separated fields.
fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
}

fn text_of(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn set_mode(p: &Path, mode: u32) {
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// `name` on PATH, or (for the daemons, which a user's PATH may lack) in an sbin.
fn find_binary(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin", "/usr/local/sbin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| {
            p.metadata()
                .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
}

fn is_root() -> bool {
    // SAFETY: geteuid(2) has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// 1 KiB from /dev/urandom, readable by its owner only (as munged requires).
fn write_munge_key(path: &Path) {
    let mut key = [0u8; 1024];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut key))
        .expect("read /dev/urandom");
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
        .and_then(|mut f| f.write_all(&key))
        .expect("write the munge key");
}

/// This host's name up to the first dot (what slurmctld and slurmd compare with
/// `SlurmctldHost` and `NodeName`).
fn short_hostname() -> String {
    let full = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_else(|_| {
        let o = Command::new("hostname").output().expect("hostname");
        text_of(&o.stdout)
    });
    full.trim()
        .split('.')
        .next()
        .unwrap_or("localhost")
        .to_string()
}

/// MemTotal in MiB less 5% (at least 256 MiB) for the system.
fn real_memory_mb() -> u64 {
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let kib: u64 = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(1 << 20);
    let mib = kib / 1024;
    mib.saturating_sub((mib / 20).max(256)).max(100)
}

/// Two ports no other cluster of this process has, free to bind now, and below the
/// ephemeral range (so outgoing connections do not take them meanwhile when possible).
fn free_ports() -> [u16; 2] {
    use rand::Rng;
    static TAKEN: Mutex<BTreeSet<u16>> = Mutex::new(BTreeSet::new());
    let mut taken = TAKEN.lock().unwrap_or_else(|e| e.into_inner());
    let ephemeral_low: u16 = std::fs::read_to_string("/proc/sys/net/ipv4/ip_local_port_range")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(32768);
    let range = if ephemeral_low > 12000 {
        10000..ephemeral_low
    } else {
        40000..60000
    };
    let mut rng = rand::thread_rng();
    let mut pick = || loop {
        let p = rng.gen_range(range.clone());
        if !taken.contains(&p) && std::net::TcpListener::bind(("0.0.0.0", p)).is_ok() {
            taken.insert(p);
            return p;
        }
    };
    [pick(), pick()]
}

struct SlurmConf<'a> {
    dir: &'a Path,
    name: &'a str,
    node: &'a str,
    cpus: usize,
    real_memory_mb: u64,
    ctld_port: u16,
    slurmd_port: u16,
    socket: &'a Path,
}

fn slurm_conf(c: &SlurmConf) -> String {
    let d = c.dir.display();
    format!(
        "\
# A one-node test cluster (vestib-tests, tests/slurm_cluster.rs).
ClusterName={name}
SlurmctldHost={node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={socket}
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/run/slurmctld.pid
SlurmdPidFile={d}/run/slurmd.pid
SlurmctldLogFile={d}/log/slurmctld.log
SlurmdLogFile={d}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig={d}/plugstack.conf
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={d}/log/jobcomp.txt
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,sched_interval=1,bf_interval=1
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=2
SlurmdParameters=config_overrides
NodeName={node} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem} State=UNKNOWN
PartitionName=batch Nodes={node} Default=YES MaxTime=INFINITE State=UP
",
        name = c.name,
        node = c.node,
        ctld_port = c.ctld_port,
        slurmd_port = c.slurmd_port,
        socket = c.socket.display(),
        cpus = c.cpus,
        mem = c.real_memory_mb,
    )
}

/// An array task's script: `task.sh OUT LONG` writes `OUT/task_<id>.start` as it starts,
/// sleeps 1 s (20 s for task `LONG`), then writes `OUT/task_<id>.txt`: the task id, its
/// CPUs, and its start and end (seconds since the epoch).
const TASK_SH: &str = r#"#!/bin/sh
out=$1
id=$SLURM_ARRAY_TASK_ID
start=$(date +%s.%N)
echo "$start" > "$out/task_$id.start"
if [ "$id" = "$2" ]; then sleep 20; else sleep 1; fi
end=$(date +%s.%N)
echo "$id $SLURM_CPUS_PER_TASK $start $end" > "$out/task_$id.tmp"
mv "$out/task_$id.tmp" "$out/task_$id.txt"
"#;

/// Writes [`TASK_SH`] into the cluster's directory and makes `out` there.
fn task_script(cluster: &Cluster, out: &str) -> (PathBuf, PathBuf) {
    let script = cluster.dir().join("task.sh");
    if !script.exists() {
        std::fs::write(&script, TASK_SH).unwrap();
        set_mode(&script, 0o755);
    }
    let out = cluster.dir().join(out);
    std::fs::create_dir(&out).unwrap();
    (script, out)
}

/// A task's line: id, CPUs per task, start, end.
fn task_line(out: &Path, id: u32) -> (u32, String, f64, f64) {
    let p = out.join(format!("task_{id}.txt"));
    let s = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let f: Vec<&str> = s.split_whitespace().collect();
    assert_eq!(f.len(), 4, "{}: {s:?}", p.display());
    (
        f[0].parse().unwrap(),
        f[1].to_string(),
        f[2].parse().unwrap(),
        f[3].parse().unwrap(),
    )
}

fn mtime(p: &Path) -> std::time::SystemTime {
    p.metadata()
        .and_then(|m| m.modified())
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_job_array_and_a_dependent_job_run_on_the_one_node_cluster() {
    let t0 = Instant::now();
    let Some(cluster) = Cluster::start() else {
        return;
    };
    let started = t0.elapsed();
    let (script, out) = task_script(&cluster, "array");
    let log = |name: &str| format!("--output={}/{name}", cluster.dir().display());

    // Six one-second tasks, two at a time, then a job after all of them.
    let array = cluster.sbatch([
        "--array=0-5%2".to_string(),
        "--cpus-per-task=1".into(),
        "--job-name=smoke".into(),
        log("array-%A_%a.out"),
        script.display().to_string(),
        out.display().to_string(),
        "none".into(),
    ]);
    let marker = out.join("after-all.marker");
    let after = cluster.sbatch([
        format!("--dependency=afterany:{array}"),
        log("after-%j.out"),
        "--wrap".into(),
        format!("date +%s.%N > {}", marker.display()),
    ]);
    let ends = cluster.wait_done(&[array, after], Duration::from_secs(40));
    let completed = JobEnd {
        state: "COMPLETED".into(),
        exit_code: 0,
        signal: 0,
    };
    let mut expected: BTreeMap<String, JobEnd> = (0..6)
        .map(|t| (format!("{array}_{t}"), completed.clone()))
        .collect();
    expected.insert(after.to_string(), completed.clone());
    assert_eq!(ends, expected, "{}", cluster.logs());

    let tasks: Vec<_> = (0..6).map(|t| task_line(&out, t)).collect();
    for (t, (id, cpus, start, end)) in tasks.iter().enumerate() {
        assert_eq!(*id as usize, t);
        assert_eq!(cpus, "1", "task {t}: SLURM_CPUS_PER_TASK");
        assert!(end - start >= 0.9, "task {t} ran {start}..{end}");
    }
    let marker_time: f64 = std::fs::read_to_string(&marker)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    for t in 0..6u32 {
        let task_file = out.join(format!("task_{t}.txt"));
        assert!(
            mtime(&marker) > mtime(&task_file),
            "the dependent job ran before task {t} ended"
        );
        assert!(marker_time > tasks[t as usize].3);
    }
    // At most two at once (%2); and two did share the node when it has the CPUs.
    let most_at_once = tasks
        .iter()
        .map(|&(_, _, s, _)| {
            tasks
                .iter()
                .filter(|&&(_, _, s2, e2)| s2 <= s && s < e2)
                .count()
        })
        .max()
        .unwrap();
    assert!(
        most_at_once <= 2,
        "{most_at_once} tasks ran at once: {tasks:?}"
    );
    if cluster.cpus() >= 2 {
        assert_eq!(
            most_at_once, 2,
            "the tasks never shared the node: {tasks:?}"
        );
    }

    // A second array; task 1 is cancelled while it sleeps, the others complete.
    let (script, out) = task_script(&cluster, "cancelled");
    let array = cluster.sbatch([
        "--array=0-3".to_string(),
        "--cpus-per-task=1".into(),
        log("cancel-%A_%a.out"),
        script.display().to_string(),
        out.display().to_string(),
        "1".into(),
    ]);
    let t_wait = Instant::now();
    while !out.join("task_1.start").exists() {
        assert!(
            t_wait.elapsed() < Duration::from_secs(20),
            "task 1 never started\n{}",
            cluster.logs()
        );
        sleep(Duration::from_millis(100));
    }
    cluster.cancel(format!("{array}_1"));
    let ends = cluster.wait_done(&[array], Duration::from_secs(30));
    assert_eq!(ends.len(), 4, "{ends:?}");
    for t in [0, 2, 3] {
        assert_eq!(ends[&format!("{array}_{t}")], completed, "task {t}");
        assert_eq!(task_line(&out, t).0, t);
    }
    assert_eq!(ends[&format!("{array}_1")].state, "CANCELLED", "{ends:?}");
    assert!(
        !out.join("task_1.txt").exists(),
        "the cancelled task finished"
    );

    let total = t0.elapsed();
    eprintln!(
        "slurm smoke test: cluster up in {:.1} s, all done in {:.1} s",
        started.as_secs_f64(),
        total.as_secs_f64()
    );
    assert!(total < Duration::from_secs(60), "took {total:?}");
}

#[test]
fn two_clusters_side_by_side_keep_to_their_own_jobs() {
    let (Some(a), Some(b)) = std::thread::scope(|s| {
        let named = |n: &str| {
            let test = std::thread::current()
                .name()
                .unwrap_or("two clusters")
                .to_string();
            std::thread::Builder::new().name(format!("{test} ({n})"))
        };
        let a = named("a").spawn_scoped(s, Cluster::start).unwrap();
        let b = named("b").spawn_scoped(s, Cluster::start).unwrap();
        (a.join().unwrap(), b.join().unwrap())
    }) else {
        return;
    };
    assert_ne!(a.dir(), b.dir());
    let conf_a = std::fs::read_to_string(a.conf()).unwrap();
    let conf_b = std::fs::read_to_string(b.conf()).unwrap();
    for key in ["SlurmctldPort", "SlurmdPort", "AuthInfo"] {
        assert_ne!(field(&conf_a, key), field(&conf_b, key), "{key}");
    }
    let job = |c: &Cluster| {
        let out = c.dir().join("whoami.txt");
        c.sbatch([
            format!("--output={}/whoami.out", c.dir().display()),
            "--wrap".into(),
            format!("echo $SLURM_CLUSTER_NAME $SLURM_JOB_ID > {}", out.display()),
        ])
    };
    let (ja, jb) = (job(&a), job(&b));
    for (c, j) in [(&a, ja), (&b, jb)] {
        let ends = c.wait_done(&[j], Duration::from_secs(30));
        assert_eq!(ends[&j.to_string()].state, "COMPLETED");
        let who = std::fs::read_to_string(c.dir().join("whoami.txt")).unwrap();
        assert_eq!(who.trim(), format!("{} {j}", c.name));
        // Each cluster's queue and job records hold its own jobs only.
        let o = c.run("scontrol", ["show", "job", "-o"]);
        let names: BTreeSet<String> = text_of(&o.stdout)
            .lines()
            .filter_map(|l| field(l, "WorkDir").map(String::from))
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}

#[test]
fn a_panicking_test_still_stops_the_daemons_and_its_jobs() {
    let Some(cluster) = Cluster::start() else {
        return;
    };
    let mut seen = None;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // Moved into the closure, so the panic's unwinding drops it.
        let cluster = cluster;
        let out = cluster.dir().join("sleeping.start");
        let job = cluster.sbatch([
            format!("--output={}/sleep.out", cluster.dir().display()),
            "--wrap".into(),
            format!("touch {}; sleep 300", out.display()),
        ]);
        let t0 = Instant::now();
        while !out.exists() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "job {job} never started"
            );
            sleep(Duration::from_millis(100));
        }
        let daemons: Vec<i32> = cluster
            .daemons
            .iter()
            .map(|d| d.child.id() as i32)
            .collect();
        let running = cluster.leftover_processes();
        assert!(
            running.len() > daemons.len(),
            "the job's processes carry the cluster's environment: {running:?} {daemons:?}"
        );
        let marker = format!("{MARKER}={}", cluster.dir().display());
        let conf = format!("SLURM_CONF={}", cluster.conf().display());
        seen = Some((daemons, marker, conf, cluster.dir().to_path_buf()));
        panic!("a deliberate panic with a job running (expected in this test's output)");
    }));
    assert!(result.is_err());
    let (daemons, marker, conf, dir) = seen.expect("the closure got as far as its panic");
    for pid in daemons {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        assert!(stat.is_empty(), "daemon {pid} still exists: {stat}");
    }
    let left = processes_with_env(&[marker.as_bytes(), conf.as_bytes()]);
    assert!(left.is_empty(), "left running: {left:?}");
    assert!(!dir.exists(), "{} not removed", dir.display());
}
