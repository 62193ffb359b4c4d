//! Typed results and `results.csv`.
//!
//! A [`Row`] is built from typed values: the identity of its work unit ([`Id`]: study kind,
//! engine, target level, case) and what was measured ([`Measured`]). Strings appear only where
//! the CSV is written ([`Row::to_csv`]) and read back on resume ([`Stored`]). The columns are
//! documented in `docs/scenarios.md`; each row is appended and flushed as it is done, so an
//! interrupted study loses nothing.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use entrain_dem::Scheme;

use crate::RunnerError;
use crate::level::{Engine, Level};

/// The column names of `results.csv`, in order. Units: seconds, or dimensionless.
pub const COLUMNS: [&str; 16] = [
    "study",
    "engine",
    "level",
    "f_over_w",
    "t_s",
    "t_norm",
    "i_norm",
    "lambda_reached",
    "pockets",
    "converged",
    "runs",
    "dt_s",
    "error",
    "wall_s",
    "key",
    "note",
];

/// Which kind of study made a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Threshold points (force–duration combinations reaching a level).
    Threshold,
    /// Theory curves (closed form and exact model).
    Theory,
    /// A force × duration grid, each cell classified.
    Sweep,
    /// One recorded run.
    Run,
    /// Run time against error.
    Convergence,
    /// Single impacts.
    Impact,
    /// The virtual electromagnet experiment.
    Electromagnet,
}

/// What a unit is, when that is more than its target: the setting of a convergence point, the
/// speeds of an impact, the kind of an electromagnet fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Case {
    /// A step as a fraction of the stability limit, with an integrator.
    Step {
        /// The integrator.
        scheme: Scheme,
        /// dt over the limit.
        fraction: f64,
    },
    /// A normal and shear stiffness (N/m) at the scenario's step policy.
    Stiffness(f64),
    /// An impact with a tangential speed (m/s) and a spin (rad/s).
    Impact {
        /// Tangential speed (m/s).
        tangential: f64,
        /// Spin (rad/s).
        spin: f64,
    },
    /// A force fitted to a tracked trajectory.
    FitForce,
    /// The magnet constant fitted to the force fits.
    FitC,
}

impl Case {
    fn label(&self) -> String {
        match self {
            Case::Step { scheme, fraction } => format!("{scheme:?}:dt={fraction}"),
            Case::Stiffness(k) => format!("k={k:e}"),
            Case::Impact { tangential, spin } => format!("vt={tangential}:w={spin}"),
            Case::FitForce => "fit_force".into(),
            Case::FitC => "fit_c".into(),
        }
    }
}

/// What a model says happened, as a class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observed {
    /// λ < 0.5 (electromagnet classes, paper §3.1).
    Below,
    /// 0.5 ≤ λ < 1: "prior to movement".
    Near,
    /// Over the crest: "movement".
    Moved,
    /// Rocked in its pocket and fell back.
    Rocked,
    /// Came to rest this many pockets downstream.
    Pockets(usize),
}

impl Observed {
    fn label(&self) -> String {
        match self {
            Observed::Below => "below".into(),
            Observed::Near => "near".into(),
            Observed::Moved => "moved".into(),
            Observed::Rocked => "rocked".into(),
            Observed::Pockets(k) => format!("pockets={k}"),
        }
    }

    fn parse(text: &str) -> Option<Observed> {
        Some(match text {
            "below" => Observed::Below,
            "near" => Observed::Near,
            "moved" => Observed::Moved,
            "rocked" => Observed::Rocked,
            _ => Observed::Pockets(text.strip_prefix("pockets=")?.parse().ok()?),
        })
    }
}

/// The identity of a row: which unit of which study, as the study made it.
#[derive(Debug, Clone, PartialEq)]
pub struct Id {
    /// Study name (from the scenario).
    pub study: String,
    /// The kind of study.
    pub kind: Kind,
    /// The model that answered.
    pub engine: Engine,
    /// The level searched for, if the unit is a search.
    pub target: Option<Level>,
    /// The unit's setting, when it has one beyond the target.
    pub case: Option<Case>,
    /// Identity of the unit within its study, used to resume (unique per study).
    pub key: String,
}

/// What one unit measured. `None` is "not computed".
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measured {
    /// The class of the response, for units that classify.
    pub outcome: Option<Observed>,
    /// Force over the grain's weight.
    pub f_over_w: Option<f64>,
    /// Pulse duration (s).
    pub t_s: Option<f64>,
    /// Duration over the free-fall time over one diameter, √(2 d / g).
    pub t_norm: Option<f64>,
    /// Normalised impulse ∫F dt / (W t_ff) (= F/W · T/t_ff for a rectangular pulse).
    pub i_norm: Option<f64>,
    /// Largest mobility λ reached.
    pub lambda_reached: Option<f64>,
    /// Pockets passed downstream.
    pub pockets: Option<usize>,
    /// Whether the search or fit met its tolerance.
    pub converged: bool,
    /// Simulations this row took.
    pub runs: u64,
    /// Time step (s; the DEM only).
    pub dt_s: Option<f64>,
    /// Relative error against the reference of the study.
    pub error: Option<f64>,
    /// Wall-clock time of this row (s).
    pub wall_s: f64,
    /// Free text (commas are replaced in the CSV).
    pub note: String,
}

/// One result: a threshold point, a sweep cell, a convergence run, an electromagnet shot.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Which unit.
    pub id: Id,
    /// What it measured.
    pub m: Measured,
}

fn number(x: Option<f64>) -> String {
    match x {
        Some(x) if !x.is_nan() => format!("{x:e}"),
        _ => String::new(),
    }
}

fn clean(s: &str) -> String {
    s.replace([',', '\n', '\r'], ";")
}

impl Row {
    /// The `level` column: the unit's case, else its target, else the observed class.
    pub fn level_label(&self) -> String {
        if let Some(c) = &self.id.case {
            c.label()
        } else if let Some(t) = &self.id.target {
            t.label()
        } else {
            self.m.outcome.map(|o| o.label()).unwrap_or_default()
        }
    }

    /// The CSV line (no newline).
    pub fn to_csv(&self) -> String {
        let m = &self.m;
        [
            clean(&self.id.study),
            self.id.engine.name().to_string(),
            clean(&self.level_label()),
            number(m.f_over_w),
            number(m.t_s),
            number(m.t_norm),
            number(m.i_norm),
            number(m.lambda_reached),
            m.pockets.map_or_else(|| "-1".into(), |p| p.to_string()),
            m.converged.to_string(),
            m.runs.to_string(),
            number(m.dt_s),
            number(m.error),
            format!("{:.6}", m.wall_s),
            clean(&self.id.key),
            clean(&m.note),
        ]
        .join(",")
    }
}

/// A row read back from `results.csv` when resuming: its study and key, and the measured
/// values as written. The identity is the study's to give again ([`Stored::row`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Stored {
    /// Study name.
    pub study: String,
    /// Unit key.
    pub key: String,
    level: String,
    measured: Measured,
}

impl Stored {
    /// Parses a line written by [`Row::to_csv`]; `None` for a line that is not one (a line cut
    /// by an interruption).
    pub fn parse(line: &str) -> Option<Stored> {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != COLUMNS.len() {
            return None;
        }
        let f = |s: &str| -> Option<Option<f64>> {
            if s.is_empty() {
                Some(None)
            } else {
                s.parse::<f64>().ok().map(Some)
            }
        };
        let pockets: i64 = c[8].parse().ok()?;
        Some(Stored {
            study: c[0].into(),
            key: c[14].into(),
            level: c[2].into(),
            measured: Measured {
                outcome: None,
                f_over_w: f(c[3])?,
                t_s: f(c[4])?,
                t_norm: f(c[5])?,
                i_norm: f(c[6])?,
                lambda_reached: f(c[7])?,
                pockets: usize::try_from(pockets).ok(),
                converged: c[9].parse().ok()?,
                runs: c[10].parse().ok()?,
                dt_s: f(c[11])?,
                error: f(c[12])?,
                wall_s: c[13].parse().ok()?,
                note: c[15].into(),
            },
        })
    }

    /// The row of unit `id`: the values as stored, the identity as the study gives it; the
    /// `level` column is read as the observed class only when the identity has neither a case
    /// nor a target (then that is what it holds).
    pub fn row(&self, id: Id) -> Row {
        let mut m = self.measured.clone();
        if id.case.is_none() && id.target.is_none() {
            m.outcome = Observed::parse(&self.level);
        }
        Row { id, m }
    }
}

/// `results.csv`, opened for appending; every row is flushed to disk as it is written.
#[derive(Debug)]
pub struct ResultsFile {
    path: PathBuf,
    file: File,
    done: Vec<Stored>,
}

fn header() -> String {
    COLUMNS.join(",")
}

impl ResultsFile {
    /// Opens (or creates with its header) the file; with `resume`, the rows already there are
    /// kept and reported by [`ResultsFile::find`], else the file is started afresh.
    pub fn open(path: &Path, resume: bool) -> Result<Self, RunnerError> {
        let io = |e: std::io::Error| RunnerError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        let mut done = vec![];
        let mut lines = vec![];
        if path.exists() && resume {
            let reader = BufReader::new(File::open(path).map_err(io)?);
            for (n, line) in reader.lines().enumerate() {
                let line = line.map_err(io)?;
                if n == 0 || line.trim().is_empty() {
                    continue;
                }
                // A line cut by an interruption is dropped; its run is done again.
                if let Some(row) = Stored::parse(&line) {
                    done.push(row);
                    lines.push(line);
                }
            }
        }
        // Rewrite the file (without a torn last line) through a temporary and a rename.
        let mut text = header();
        text.push('\n');
        for l in &lines {
            text.push_str(l);
            text.push('\n');
        }
        write_atomic(path, text.as_bytes())?;
        let file = OpenOptions::new().append(true).open(path).map_err(io)?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            done,
        })
    }

    /// Rows found on disk when resuming.
    pub fn done(&self) -> &[Stored] {
        &self.done
    }

    /// The stored row of `study` with `key`, if any.
    pub fn find(&self, study: &str, key: &str) -> Option<&Stored> {
        self.done.iter().find(|r| r.study == study && r.key == key)
    }

    /// Appends a row and flushes it to disk.
    pub fn append(&mut self, row: &Row) -> Result<(), RunnerError> {
        let io = |e: std::io::Error| RunnerError::Io {
            path: self.path.clone(),
            source: e,
        };
        writeln!(self.file, "{}", row.to_csv()).map_err(io)?;
        self.file.flush().map_err(io)?;
        self.file.sync_data().map_err(io)?;
        Ok(())
    }
}

/// The whole `results.csv` of a run: the header and every row in order.
pub fn csv_text(rows: &[Row]) -> String {
    let mut text = header();
    text.push('\n');
    for r in rows {
        text.push_str(&r.to_csv());
        text.push('\n');
    }
    text
}

/// Writes `contents` to `path` through a temporary file and a rename, so a reader never sees a
/// half-written file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), RunnerError> {
    let io = |e: std::io::Error| RunnerError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = File::create(&tmp).map_err(io)?;
        f.write_all(contents).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(target: Option<Level>) -> Id {
        Id {
            study: "s".into(),
            kind: Kind::Threshold,
            engine: Engine::Dem,
            target,
            case: None,
            key: "k1".into(),
        }
    }

    #[test]
    fn rows_round_trip_and_a_torn_line_is_dropped_on_resume() {
        let dir = std::env::temp_dir().join(format!("entrain-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("results.csv");
        let row = Row {
            id: id(Some(Level::Lambda(0.27))),
            m: Measured {
                f_over_w: Some(1.5),
                t_s: Some(2e-3),
                t_norm: Some(0.05),
                i_norm: Some(0.075),
                pockets: Some(1),
                converged: true,
                runs: 12,
                dt_s: Some(4e-7),
                wall_s: 0.25,
                note: "a,b".into(),
                ..Measured::default()
            },
        };
        {
            let mut f = ResultsFile::open(&path, false).unwrap();
            f.append(&row).unwrap();
        }
        // An interruption in the middle of a line.
        std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap()
            .write_all(b"s,dem,lambda=1,2.0")
            .unwrap();
        let f = ResultsFile::open(&path, true).unwrap();
        assert_eq!(f.done().len(), 1);
        let back = f.find("s", "k1").unwrap().row(row.id.clone());
        assert_eq!(back.m.note, "a;b");
        assert!(back.m.lambda_reached.is_none());
        assert_eq!(back.m.t_s, Some(2e-3));
        assert_eq!(
            back.to_csv(),
            Row {
                m: Measured {
                    note: "a;b".into(),
                    ..row.m.clone()
                },
                ..row.clone()
            }
            .to_csv()
        );
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 2, "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_level_column_is_the_case_else_the_target_else_the_class() {
        let mut row = Row {
            id: id(None),
            m: Measured {
                outcome: Some(Observed::Pockets(3)),
                ..Measured::default()
            },
        };
        assert_eq!(row.level_label(), "pockets=3");
        let stored = Stored::parse(&row.to_csv()).unwrap();
        assert_eq!(
            stored.row(row.id.clone()).m.outcome,
            Some(Observed::Pockets(3))
        );
        row.id.target = Some(Level::Pockets {
            k: 1,
            theory_lambda: 1.0,
        });
        assert_eq!(row.level_label(), "pockets=1");
        assert_eq!(
            Stored::parse(&row.to_csv())
                .unwrap()
                .row(row.id.clone())
                .m
                .outcome,
            None
        );
        row.id.case = Some(Case::Stiffness(1e6));
        assert_eq!(row.level_label(), "k=1e6");
    }
}
