//! `entrain slurm`: a Slurm job array of a scenario's shards and a merge job that waits for it
//! (`--dependency=afterok`), written as sbatch scripts and, with `--submit`, submitted with
//! `sbatch`. Slurm does the scheduling; this only writes what it is given.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::RunnerError;
use crate::results::write_atomic;
use crate::shard::shell_quote;

/// What the job array asks of Slurm.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The run's output folder (shards in `OUT/shards/I`, scripts and logs in `OUT/slurm`).
    pub out: PathBuf,
    /// Array tasks, one shard each, in [1, `crate::shard::MAX_SHARDS`].
    pub tasks: usize,
    /// `--partition`, when given.
    pub partition: Option<String>,
    /// `--time` per task, HH:MM:SS (or D-HH:MM:SS), when given.
    pub time: Option<String>,
    /// CPUs per task (each task's `--threads`), ≥ 1.
    pub cpus_per_task: usize,
    /// The `--set` overrides, `PATH=VALUE`, in order.
    pub overrides: Vec<String>,
    /// The `entrain` the tasks run (absolute).
    pub binary: PathBuf,
}

/// The scripts written.
#[derive(Debug, Clone, PartialEq)]
pub struct Scripts {
    /// The job array: one task per shard.
    pub array: PathBuf,
    /// The merge job.
    pub merge: PathBuf,
}

/// Checks a Slurm time limit: `MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM` or `D-HH:MM:SS`
/// (sbatch's forms), digits only.
pub fn valid_time(t: &str) -> bool {
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let digits = |s: &str| !s.is_empty() && s.len() <= 4 && s.chars().all(|c| c.is_ascii_digit());
    let parts: Vec<&str> = rest.split(':').collect();
    days.is_none_or(digits)
        && !parts.is_empty()
        && parts.len() <= 3
        && parts.iter().all(|p| digits(p))
}

impl SlurmOptions {
    /// Checks the options; the message names the option and its valid range.
    pub fn check(&self) -> Result<(), RunnerError> {
        let max = crate::shard::MAX_SHARDS;
        if self.tasks == 0 || self.tasks > max {
            return Err(RunnerError::Usage(format!(
                "--tasks {} is out of range: 1 to {max}",
                self.tasks
            )));
        }
        if self.cpus_per_task == 0 || self.cpus_per_task > crate::limits::max_threads() {
            return Err(RunnerError::Usage(format!(
                "--cpus-per-task {} is out of range: 1 to {}",
                self.cpus_per_task,
                crate::limits::max_threads()
            )));
        }
        if let Some(t) = &self.time
            && !valid_time(t)
        {
            return Err(RunnerError::Usage(format!(
                "--time {t}: write HH:MM:SS (or MM, MM:SS, D-HH, D-HH:MM, D-HH:MM:SS), as sbatch takes it"
            )));
        }
        if let Some(p) = &self.partition
            && (p.is_empty()
                || !p
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.,".contains(c)))
        {
            return Err(RunnerError::Usage(format!(
                "--partition `{p}`: a partition name is letters, digits, '-', '_', '.' (',' between several)"
            )));
        }
        Ok(())
    }

    /// The job array's script.
    pub fn array_script(&self, name: &str) -> String {
        let q = |p: &Path| shell_quote(&p.display().to_string());
        let logs = self.out.join("slurm");
        let mut s = String::from("#!/bin/bash\n");
        s.push_str(&format!("#SBATCH --job-name=entrain-{name}\n"));
        s.push_str(&format!("#SBATCH --array=0-{}\n", self.tasks - 1));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={}\n", self.cpus_per_task));
        if let Some(t) = &self.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &self.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        s.push_str(&format!(
            "#SBATCH --output={}/task-%a.log\n",
            logs.display()
        ));
        s.push_str(
            "# One shard of the scenario per array task; a rerun task resumes its shard.\n\
             set -euo pipefail\n",
        );
        let sets: String = self
            .overrides
            .iter()
            .map(|o| format!(" \\\n  --set {}", shell_quote(o)))
            .collect();
        s.push_str(&format!(
            "exec {} run {} \\\n  --out {} \\\n  --shard \"$SLURM_ARRAY_TASK_ID/{}\" \\\n  --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" \\\n  --resume --quiet{sets}\n",
            q(&self.binary),
            q(&self.scenario),
            q(&self.out),
            self.tasks
        ));
        s
    }

    /// The merge job's script (submitted with `--dependency=afterok:<array>`).
    pub fn merge_script(&self, name: &str) -> String {
        let q = |p: &Path| shell_quote(&p.display().to_string());
        let mut s = String::from("#!/bin/bash\n");
        s.push_str(&format!("#SBATCH --job-name=entrain-{name}-merge\n"));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={}\n", self.cpus_per_task));
        if let Some(t) = &self.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &self.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        s.push_str(&format!(
            "#SBATCH --output={}/merge.log\n",
            self.out.join("slurm").display()
        ));
        s.push_str("# Gathers the shards into results.csv, summary.json and the figures.\n");
        s.push_str("set -euo pipefail\n");
        s.push_str(&format!(
            "exec {} merge {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
            q(&self.binary),
            q(&self.out)
        ));
        s
    }

    /// Writes both scripts into `OUT/slurm/`.
    pub fn write(&self, name: &str) -> Result<Scripts, RunnerError> {
        self.check()?;
        let dir = self.out.join("slurm");
        std::fs::create_dir_all(&dir).map_err(|source| RunnerError::Io {
            path: dir.clone(),
            source,
        })?;
        let array = dir.join("array.sbatch");
        let merge = dir.join("merge.sbatch");
        write_atomic(&array, self.array_script(name).as_bytes())?;
        write_atomic(&merge, self.merge_script(name).as_bytes())?;
        Ok(Scripts { array, merge })
    }
}

/// Submits the array, then the merge job after it; returns their job ids.
pub fn submit(scripts: &Scripts) -> Result<(String, String), RunnerError> {
    let array = sbatch(&[], &scripts.array)?;
    let merge = sbatch(&[format!("--dependency=afterok:{array}")], &scripts.merge)?;
    Ok((array, merge))
}

/// `sbatch --parsable [args] script`: the job id it prints (before any `;cluster`).
fn sbatch(args: &[String], script: &Path) -> Result<String, RunnerError> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            RunnerError::Usage(format!(
                "sbatch could not be started ({e}): is this a Slurm login node? The script is {}",
                script.display()
            ))
        })?;
    if !output.status.success() {
        return Err(RunnerError::Usage(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let id = text
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(RunnerError::Usage(format!(
            "sbatch {} printed no job id: `{}`",
            script.display(),
            text.trim()
        )));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> SlurmOptions {
        SlurmOptions {
            scenario: "/data/my scenario.ron".into(),
            out: "/scratch/out".into(),
            tasks: 4,
            partition: Some("short".into()),
            time: Some("01:00:00".into()),
            cpus_per_task: 2,
            overrides: vec!["studies[0].tolerance=1e-4".into()],
            binary: "/opt/entrain/bin/entrain".into(),
        }
    }

    #[test]
    fn the_array_script_runs_one_shard_per_task() {
        let s = options().array_script("paper");
        for line in [
            "#SBATCH --array=0-3",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --time=01:00:00",
            "#SBATCH --partition=short",
            "#SBATCH --output=/scratch/out/slurm/task-%a.log",
            "exec /opt/entrain/bin/entrain run '/data/my scenario.ron'",
            "--shard \"$SLURM_ARRAY_TASK_ID/4\"",
            "--threads \"${SLURM_CPUS_PER_TASK:-1}\"",
            "--set 'studies[0].tolerance=1e-4'",
        ] {
            assert!(s.contains(line), "no `{line}` in\n{s}");
        }
        let m = options().merge_script("paper");
        assert!(m.contains("exec /opt/entrain/bin/entrain merge /scratch/out"));
    }

    #[test]
    fn bad_options_name_the_option_and_range() {
        for (o, want) in [
            (
                SlurmOptions {
                    tasks: 0,
                    ..options()
                },
                "--tasks 0 is out of range: 1 to",
            ),
            (
                SlurmOptions {
                    cpus_per_task: 0,
                    ..options()
                },
                "--cpus-per-task 0",
            ),
            (
                SlurmOptions {
                    time: Some("1h".into()),
                    ..options()
                },
                "--time 1h",
            ),
            (
                SlurmOptions {
                    partition: Some("a b".into()),
                    ..options()
                },
                "--partition `a b`",
            ),
        ] {
            let e = o.check().unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        for t in ["30", "30:00", "01:00:00", "2-00", "2-00:00", "2-00:00:00"] {
            assert!(valid_time(t), "{t}");
        }
        for t in ["", "1h", "1:2:3:4", "-1", "a-01"] {
            assert!(!valid_time(t), "{t}");
        }
    }
}
