//! Sharded runs: `run --shard I/N` computes only shard I's share of every study's work units
//! into `OUT/shards/I/`, and [`merge`] gathers the shards into the files a single run of the
//! same scenario writes. The partition is a pure function of the units' keys and cost
//! estimates, so every shard computes it alike without talking to the others — what a Slurm
//! job array needs (`docs/cluster.md`).
//!
//! Merging is a resumed run: the shards' rows go into `OUT/results.csv` and their side files
//! (records, drives) into `OUT`, and the scenario is then run with `--resume`, which finds
//! every unit done and only does what is not a unit — the figures, `summary.json`, studies
//! that are not split into units (they run at the merge; [`crate::studies::StudySpec::in_shards`])
//! and the later stages of studies whose second stage needs their first. The merged files are
//! therefore the single run's own, not a re-assembly that could drift from it.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::results::write_atomic;
use crate::run::{RunOptions, Summary, run};
use crate::scenario::{Loaded, Override, load_with};

/// The most shards a run may be cut into: beyond, a shard holds hardly a unit of a typical
/// scenario and the folder listing alone gets slow.
pub const MAX_SHARDS: usize = 10_000;

/// The record of a shard, `OUT/shards/I/shard.json`: written when the shard starts, and again
/// with `complete: true` when it has done all its units.
pub const SHARD_FILE: &str = "shard.json";

/// This run is shard `index` of `count` (0 ≤ index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            format!(
                "`{s}` is not a shard: write I/N with 0 ≤ I < N ≤ {MAX_SHARDS}, e.g. 0/4 (Slurm: $SLURM_ARRAY_TASK_ID/N)"
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The shard's folder in the run's output folder.
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join("shards").join(self.index.to_string())
    }

    /// Which of `units` (their costs and keys, in the study's order) are this shard's.
    pub fn mine(&self, costs: &[f64], keys: &[String]) -> Vec<bool> {
        assign(costs, keys, self.count)
            .into_iter()
            .map(|s| s == self.index)
            .collect()
    }
}

/// The shard of each unit: the longest-processing-time rule (Graham 1969) — units in order of
/// decreasing cost, ties by key, each to the shard with the least cost so far, ties to the
/// lowest index. Within 4/3 of the best balance; deterministic, because it reads nothing but
/// the costs and keys. A cost that is not a finite positive number counts as 1.
pub fn assign(costs: &[f64], keys: &[String], count: usize) -> Vec<usize> {
    let cost = |i: usize| {
        let c = costs[i];
        if c.is_finite() && c > 0.0 { c } else { 1.0 }
    };
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| {
        cost(b)
            .total_cmp(&cost(a))
            .then_with(|| keys[a].cmp(&keys[b]))
    });
    let mut load = vec![0.0_f64; count.max(1)];
    let mut out = vec![0; costs.len()];
    for i in order {
        let (best, _) = load
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
            .expect("at least one shard");
        out[i] = best;
        load[best] += cost(i);
    }
    out
}

/// What a shard says of itself in `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardRecord {
    /// Which shard.
    pub shard: Shard,
    /// The scenario file, absolute, as the shard read it.
    pub scenario: PathBuf,
    /// The `--set` overrides, in order, as written on the command line.
    pub overrides: Vec<String>,
    /// The fingerprint of the resolved scenario, law and bed (`run.json`'s `hash`).
    pub hash: String,
    /// The software: version and commit.
    pub software: String,
    /// Whether the shard did all its units.
    pub complete: bool,
    /// The units this shard computed or found done, so far.
    pub units: usize,
    /// When it started (s since the Unix epoch).
    pub started_s: f64,
    /// When it last wrote this record (s since the Unix epoch).
    pub updated_s: f64,
}

/// The software line every shard must share with the merge.
pub fn software() -> String {
    format!(
        "{} (commit {})",
        env!("CARGO_PKG_VERSION"),
        env!("ENTRAIN_COMMIT")
    )
}

/// Seconds since the Unix epoch.
pub fn now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Writes a shard's record (whole, through a rename).
pub fn write_record(dir: &Path, record: &ShardRecord) -> Result<(), RunnerError> {
    let text = serde_json::to_string_pretty(record).unwrap_or_default();
    write_atomic(&dir.join(SHARD_FILE), text.as_bytes()).map(|_| ())
}

/// Reads a shard's record; `None` when the shard has none (never started).
pub fn read_record(dir: &Path) -> Result<Option<ShardRecord>, RunnerError> {
    let path = dir.join(SHARD_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
            RunnerError::Usage(format!("{}: not a shard record: {e}", path.display()))
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(RunnerError::Io { path, source }),
    }
}

/// The state of every shard of a sharded output folder.
#[derive(Debug, Clone)]
pub struct Shards {
    /// The output folder.
    pub out: PathBuf,
    /// How many shards the run was cut into.
    pub count: usize,
    /// The shards that have a record, by index.
    pub records: BTreeMap<usize, ShardRecord>,
    /// Rows in each started shard's `results.csv`.
    pub rows: BTreeMap<usize, usize>,
}

impl Shards {
    /// Reads the shards of `out`; an error when there are none or they disagree on their count.
    pub fn read(out: &Path) -> Result<Shards, RunnerError> {
        let root = out.join("shards");
        let entries = std::fs::read_dir(&root).map_err(|e| {
            RunnerError::Usage(format!(
                "{}: no shards here ({e}); run `entrain run FILE --out {} --shard I/N` first",
                root.display(),
                out.display()
            ))
        })?;
        let mut records = BTreeMap::new();
        let mut rows = BTreeMap::new();
        for entry in entries {
            let entry = entry.map_err(|source| RunnerError::Io {
                path: root.clone(),
                source,
            })?;
            let Some(index) = entry
                .file_name()
                .to_str()
                .and_then(|s| s.parse::<usize>().ok())
            else {
                continue;
            };
            if let Some(r) = read_record(&entry.path())? {
                if r.shard.index != index {
                    return Err(RunnerError::Usage(format!(
                        "{}: the record says shard {}, the folder {index}",
                        entry.path().display(),
                        r.shard
                    )));
                }
                rows.insert(index, count_rows(&entry.path().join("results.csv")));
                records.insert(index, r);
            }
        }
        let counts: Vec<usize> = records.values().map(|r| r.shard.count).collect();
        let Some(&count) = counts.first() else {
            return Err(RunnerError::Usage(format!(
                "{}: no shard has started (no {SHARD_FILE})",
                root.display()
            )));
        };
        if let Some((i, r)) = records.iter().find(|(_, r)| r.shard.count != count) {
            return Err(RunnerError::Usage(format!(
                "shards of different runs in {}: shard {i} is one of {}, others of {count}",
                root.display(),
                r.shard.count
            )));
        }
        Ok(Shards {
            out: out.to_path_buf(),
            count,
            records,
            rows,
        })
    }

    /// The shards with no record (never started).
    pub fn missing(&self) -> Vec<usize> {
        (0..self.count)
            .filter(|i| !self.records.contains_key(i))
            .collect()
    }

    /// The shards that started but did not finish (failed, killed, or still running).
    pub fn unfinished(&self) -> Vec<usize> {
        self.records
            .iter()
            .filter(|(_, r)| !r.complete)
            .map(|(&i, _)| i)
            .collect()
    }

    /// The commands that (re)run the given shards, one per line: each shard by hand, and the
    /// job array's tasks when `slurm/array.sbatch` exists.
    pub fn rerun_commands(&self, shards: &[usize]) -> String {
        let Some(any) = self.records.values().next() else {
            return String::new();
        };
        let sets: String = any
            .overrides
            .iter()
            .map(|s| format!(" --set {}", shell_quote(s)))
            .collect();
        let mut text = String::new();
        for i in shards {
            text.push_str(&format!(
                "  entrain run {} --out {} --shard {i}/{} --resume{sets}\n",
                shell_quote(&any.scenario.display().to_string()),
                shell_quote(&self.out.display().to_string()),
                self.count
            ));
        }
        let script = self.out.join("slurm").join("array.sbatch");
        if script.exists() && !shards.is_empty() {
            let list: Vec<String> = shards.iter().map(|i| i.to_string()).collect();
            text.push_str(&format!(
                "  or on the cluster: sbatch --array={} {}\n",
                list.join(","),
                shell_quote(&script.display().to_string())
            ));
        }
        text
    }
}

/// Whole rows in a results file (its lines after the header; 0 when it is absent).
fn count_rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.lines().skip(1).filter(|l| !l.is_empty()).count())
        .unwrap_or(0)
}

/// `s` quoted for a POSIX shell when it needs it.
pub fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// Gathers the shards of `out` into `out/results.csv`, `summary.json` and the figures, as a
/// single run of the scenario would write them (see the module's documentation). Refuses a set
/// that is incomplete, that comes from another scenario or from other software, naming the
/// shards and saying how to rerun them.
pub fn merge(out: &Path, threads: usize, quiet: bool) -> Result<Summary, RunnerError> {
    let shards = Shards::read(out)?;
    let missing = shards.missing();
    let unfinished = shards.unfinished();
    if !missing.is_empty() || !unfinished.is_empty() {
        let mut text = format!("{}: the shards are not all done:", out.display());
        if !missing.is_empty() {
            text.push_str(&format!(" never started {missing:?};"));
        }
        if !unfinished.is_empty() {
            text.push_str(&format!(
                " started but not finished (failed, killed or still running) {unfinished:?};"
            ));
        }
        let mut todo = missing.clone();
        todo.extend(&unfinished);
        todo.sort_unstable();
        text.push_str(" rerun only those with\n");
        text.push_str(shards.rerun_commands(&todo).trim_end());
        return Err(RunnerError::Usage(text));
    }
    let first = shards.records.values().next().expect("some shard");
    let mut mismatched = vec![];
    for (i, r) in &shards.records {
        if r.software != software() {
            mismatched.push(format!(
                "shard {i} was written by entrain {} and this is {}",
                r.software,
                software()
            ));
        } else if r.hash != first.hash || r.scenario != first.scenario {
            mismatched.push(format!(
                "shard {i} ran {} (fingerprint {}), shard {} ran {} ({})",
                r.scenario.display(),
                r.hash,
                first.shard.index,
                first.scenario.display(),
                first.hash
            ));
        }
    }
    if !mismatched.is_empty() {
        return Err(RunnerError::Usage(format!(
            "{}: the shards do not belong to one run: {}",
            out.display(),
            mismatched.join("; ")
        )));
    }
    let overrides: Vec<Override> = first
        .overrides
        .iter()
        .map(|s| s.parse::<Override>().map_err(RunnerError::Usage))
        .collect::<Result<_, _>>()?;
    let loaded = load_with(&first.scenario, &overrides)?;
    let hash = crate::outdir::record(&loaded)["hash"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    if hash != first.hash {
        return Err(RunnerError::Usage(format!(
            "{} changed since the shards ran it (fingerprint {} then, {hash} now): restore it, or rerun every shard with --force",
            first.scenario.display(),
            first.hash
        )));
    }
    gather(out, &shards)?;
    crate::outdir::write_record(out, &loaded)?;
    run(
        &loaded,
        &RunOptions {
            out: Some(out.to_path_buf()),
            resume: true,
            quiet,
            threads,
            allow_large: true,
            ..RunOptions::default()
        },
    )
}

/// Files of a shard's folder that are the shard's own, not results to gather.
const OWN: [&str; 5] = [
    SHARD_FILE,
    "results.csv",
    "run.json",
    "summary.json",
    ".lock",
];

/// The shards' rows into `out/results.csv` (in shard order: the resumed run writes the final
/// file in study order) and their other files into `out`, written whole.
fn gather(out: &Path, shards: &Shards) -> Result<(), RunnerError> {
    let mut text = String::new();
    for i in 0..shards.count {
        let dir = shards.out.join("shards").join(i.to_string());
        let path = dir.join("results.csv");
        let body = std::fs::read_to_string(&path).map_err(|source| RunnerError::Io {
            path: path.clone(),
            source,
        })?;
        let mut lines = body.lines();
        let header = lines.next().unwrap_or_default();
        if text.is_empty() {
            text.push_str(header);
            text.push('\n');
        }
        for l in lines.filter(|l| !l.is_empty()) {
            text.push_str(l);
            text.push('\n');
        }
        copy_tree(&dir, out, true)?;
    }
    write_atomic(&out.join("results.csv"), text.as_bytes())?;
    Ok(())
}

/// Copies the files under `from` into `to`, keeping the tree, without the shard's own files at
/// its top.
fn copy_tree(from: &Path, to: &Path, top: bool) -> Result<(), RunnerError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunnerError::Io { path, source }
    };
    for entry in std::fs::read_dir(from).map_err(io(from))? {
        let entry = entry.map_err(io(from))?;
        let name = entry.file_name();
        let source = entry.path();
        if top && OWN.iter().any(|o| name == *o) {
            continue;
        }
        let target = to.join(&name);
        let kind = entry.file_type().map_err(io(&source))?;
        if kind.is_dir() {
            std::fs::create_dir_all(&target).map_err(io(&target))?;
            copy_tree(&source, &target, false)?;
        } else if kind.is_file() {
            let bytes = std::fs::read(&source).map_err(io(&source))?;
            write_atomic(&target, &bytes)?;
        }
    }
    Ok(())
}

/// What `entrain status` prints: per shard its rows, state and, for a running one, a rough ETA
/// from its rate so far against an even share of the scenario's estimated units.
pub fn status(out: &Path) -> Result<String, RunnerError> {
    let shards = Shards::read(out)?;
    let expected = shards.records.values().next().and_then(|r| {
        let overrides: Vec<Override> = r.overrides.iter().filter_map(|s| s.parse().ok()).collect();
        let loaded: Loaded = load_with(&r.scenario, &overrides).ok()?;
        let plan = crate::limits::estimate(&loaded, true).ok()?;
        Some(plan.total.units / shards.count as f64)
    });
    let now = now_s();
    let mut text = format!(
        "{}: {} shards ({} done, {} not finished, {} not started)\n",
        out.display(),
        shards.count,
        shards.records.values().filter(|r| r.complete).count(),
        shards.unfinished().len(),
        shards.missing().len()
    );
    for i in 0..shards.count {
        let Some(r) = shards.records.get(&i) else {
            text.push_str(&format!("  shard {i}: not started\n"));
            continue;
        };
        let rows = shards.rows.get(&i).copied().unwrap_or(0);
        if r.complete {
            text.push_str(&format!(
                "  shard {i}: done, {} units in {:.1} s\n",
                r.units,
                r.updated_s - r.started_s
            ));
            continue;
        }
        let elapsed = now - r.started_s;
        let eta = match expected {
            Some(e) if rows > 0 && e > rows as f64 => {
                format!(", ETA ~{:.0} s", elapsed / rows as f64 * (e - rows as f64))
            }
            _ => String::new(),
        };
        text.push_str(&format!(
            "  shard {i}: {rows} rows so far, {elapsed:.0} s since it started, last heard {:.0} s ago{eta}\n",
            now - r.updated_s
        ));
    }
    let todo: Vec<usize> = shards
        .missing()
        .into_iter()
        .chain(shards.unfinished())
        .collect();
    if todo.is_empty() {
        text.push_str(&format!("all done: `entrain merge {}`\n", out.display()));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        for bad in ["4/4", "1/0", "x/2", "3", "-1/2", "1/10001"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("0 ≤ I < N"), "{bad}: {e}");
        }
    }

    /// Every unit goes to exactly one shard; the loads are within the rule's 4/3 bound of the
    /// best (here bounded below by the mean and the largest unit); keys, not positions, break
    /// ties, so a reordering of equal-cost units gives each the same shard.
    #[test]
    fn the_partition_is_balanced_and_deterministic() {
        let costs: Vec<f64> = (0..97).map(|i| 1.0 + ((i * 37) % 11) as f64).collect();
        let keys: Vec<String> = (0..97).map(|i| format!("k{i:03}")).collect();
        for n in [1, 2, 3, 4, 7, 200] {
            let a = assign(&costs, &keys, n);
            assert!(a.iter().all(|&s| s < n));
            let mut load = vec![0.0; n];
            for (s, c) in a.iter().zip(&costs) {
                load[*s] += c;
            }
            let total: f64 = costs.iter().sum();
            let best = (total / n as f64).max(costs.iter().cloned().fold(0.0, f64::max));
            let worst = load.iter().cloned().fold(0.0, f64::max);
            assert!(worst <= 4.0 / 3.0 * best + 1e-9, "{n}: {worst} vs {best}");
            assert_eq!(a, assign(&costs, &keys, n));
        }
        let rev_costs: Vec<f64> = costs.iter().rev().cloned().collect();
        let rev_keys: Vec<String> = keys.iter().rev().cloned().collect();
        let a = assign(&costs, &keys, 4);
        let mut b = assign(&rev_costs, &rev_keys, 4);
        b.reverse();
        assert_eq!(a, b);
    }

    #[test]
    fn quoting_is_for_a_shell() {
        assert_eq!(shell_quote("a/b.ron"), "a/b.ron");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
        assert_eq!(
            shell_quote("studies[0].tolerance=1e-4"),
            "'studies[0].tolerance=1e-4'"
        );
    }
}
