//! The sbatch scripts of a batch: a job array whose tasks are `vestib batch run DIR`
//! (each reads `$SLURM_ARRAY_TASK_ID` and `$SLURM_CPUS_PER_TASK`), and a merge job
//! that runs after the array (`--dependency=afterany`). Resources are suggested from
//! the plan's measured cost unless given.

use super::{array_spec, io, BatchError, BatchResult, Manifest};
use std::path::{Path, PathBuf};
use std::process::Command;

/// What the array asks of Slurm.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmOptions {
    /// `--partition` (none: the cluster's default).
    pub partition: Option<String>,
    /// `--time` per task (none: suggested).
    pub time: Option<String>,
    /// `--mem` per task (none: suggested).
    pub mem: Option<String>,
    /// Tasks at once (`%K`; none: no limit).
    pub max_concurrent: Option<usize>,
    /// `--cpus-per-task`.
    pub cpus_per_task: usize,
}

/// Slurm's `--time` for `s` seconds, rounded up to whole minutes: `D-HH:MM:SS`.
pub fn time_limit(s: f64) -> String {
    let min = (s / 60.0).ceil().max(1.0) as u64;
    let (d, h, m) = (min / 1440, (min / 60) % 24, min % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:00")
    } else {
        format!("{h:02}:{m:02}:00")
    }
}

/// Suggested `--time` for the longest task: twice its estimated wall time on
/// `cpus` threads plus 5 minutes of start-up and reading slack, at least 10 minutes.
pub fn suggest_time(m: &Manifest, cpus: usize) -> String {
    let longest = m
        .tasks
        .iter()
        .map(|t| t.estimated_cpu_s)
        .fold(0.0, f64::max);
    time_limit((2.0 * longest / cpus.max(1) as f64 + 300.0).max(600.0))
}

/// Suggested `--mem`: 1.5 times the measured peak plus 256 MB for the process, at
/// least 512 MB, in whole 100 MB (`M` suffix).
pub fn suggest_mem(m: &Manifest) -> String {
    let peak = m.estimate.as_ref().map_or(0.0, |e| e.peak_rss_mb);
    let mb = ((1.5 * peak + 256.0).max(512.0) / 100.0).ceil() * 100.0;
    format!("{}M", mb as u64)
}

/// The two scripts of `dir` for tasks `ids` with `vestib` at `exe`; their paths.
pub fn write_scripts(
    dir: &Path,
    m: &Manifest,
    ids: &[usize],
    o: &SlurmOptions,
    exe: &Path,
) -> BatchResult<(PathBuf, PathBuf)> {
    let sdir = dir.join("slurm");
    std::fs::create_dir_all(sdir.join("logs")).map_err(io(&sdir))?;
    let dir = std::fs::canonicalize(dir).map_err(io(dir))?;
    let logs = dir.join("slurm").join("logs");
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let mut array = format!(
        "#!/bin/bash\n# vestib batch: the {} tasks of {} as a job array\n",
        m.kind.name(),
        dir.display()
    );
    let head = |s: &mut String, name: &str| {
        s.push_str(&format!(
            "#SBATCH --job-name=vestib-{}-{name}\n",
            m.kind.name()
        ));
        if let Some(p) = &o.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        s.push_str(&format!("#SBATCH --chdir={}\n", m.cwd.display()));
    };
    head(&mut array, "tasks");
    let spec = array_spec(ids);
    let spec = match o.max_concurrent {
        Some(k) => format!("{spec}%{k}"),
        None => spec,
    };
    array.push_str(&format!("#SBATCH --array={spec}\n"));
    array.push_str(&format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task));
    array.push_str(&format!(
        "#SBATCH --mem={}\n",
        o.mem.clone().unwrap_or_else(|| suggest_mem(m))
    ));
    array.push_str(&format!(
        "#SBATCH --time={}\n",
        o.time
            .clone()
            .unwrap_or_else(|| suggest_time(m, o.cpus_per_task))
    ));
    array.push_str(&format!(
        "#SBATCH --output={}\n",
        logs.join("task-%a.out").display()
    ));
    array.push_str(&format!(
        "set -eu\n# One task per array index; its threads are $SLURM_CPUS_PER_TASK, never more.\nexec {} batch run {} --task \"$SLURM_ARRAY_TASK_ID\"\n",
        q(exe),
        q(&dir)
    ));
    let mut merge = format!(
        "#!/bin/bash\n# vestib batch: merge the parts of {} (after the array)\n",
        dir.display()
    );
    head(&mut merge, "merge");
    merge.push_str(&format!(
        "#SBATCH --cpus-per-task=1\n#SBATCH --mem={}\n#SBATCH --time=01:00:00\n#SBATCH --output={}\n",
        o.mem.clone().unwrap_or_else(|| suggest_mem(m)),
        logs.join("merge.out").display()
    ));
    merge.push_str(&format!(
        "set -eu\nexec {} batch merge {}\n",
        q(exe),
        q(&dir)
    ));
    let a = sdir.join("array.sbatch");
    let g = sdir.join("merge.sbatch");
    super::write_atomic(&a, array.as_bytes())?;
    super::write_atomic(&g, merge.as_bytes())?;
    Ok((a, g))
}

/// `sbatch --parsable [args] script`: the job id.
pub fn sbatch(script: &Path, args: &[String]) -> BatchResult<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            format!(
                "sbatch: {e}; is Slurm installed here? (write the scripts without --submit and \
                 submit them where it is)"
            )
        })?;
    if !out.status.success() {
        return Err(BatchError::Msg(format!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    // `--parsable` prints `jobid[;cluster]`.
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(BatchError::Msg(format!(
            "sbatch printed `{}`, not a job id",
            text.trim()
        )));
    }
    Ok(id)
}

/// A string as one word for bash.
fn shell_quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_round_up_to_minutes() {
        assert_eq!(time_limit(1.0), "00:01:00");
        assert_eq!(time_limit(3601.0), "01:01:00");
        assert_eq!(time_limit(2.0 * 86400.0 + 60.0), "2-00:01:00");
        assert_eq!(shell_quote("/a b/it's"), "'/a b/it'\\''s'");
        assert_eq!(shell_quote("/tmp/x-1"), "/tmp/x-1");
    }
}
