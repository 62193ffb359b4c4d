//! Typed results and `results.csv`.
//!
//! A [`Row`] is built from typed values: the identity of its work unit ([`Id`]: study kind,
//! engine, target level, case) and what was measured ([`Measured`]). Strings appear only where
//! the CSV is written ([`Row::to_csv`]) and read back on resume ([`Stored`]). The columns are
//! documented in `docs/scenarios.md`; each row is appended and flushed as it is done, so an
//! interrupted study loses nothing.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use entrain_dem::Scheme;

use crate::RunnerError;
use crate::level::{Engine, Level};

/// The column names of `results.csv`, in order; each is documented with its unit in
/// `docs/scenarios.md`. An empty cell is "not computed" (or does not apply to the row).
pub const COLUMNS: [&str; 29] = [
    "study",
    "kind",
    "engine",
    "case",
    "target",
    "target_lambda",
    "outcome",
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
    "scheme",
    "dt_fraction",
    "stiffness_n_m",
    "tangential_speed_m_s",
    "spin_rad_s",
    "voltage_v",
    "c_n_v2",
    "c_ci95_lo_n_v2",
    "c_ci95_hi_n_v2",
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

impl Kind {
    /// The name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Threshold => "threshold",
            Kind::Theory => "theory",
            Kind::Sweep => "sweep",
            Kind::Run => "run",
            Kind::Convergence => "convergence",
            Kind::Impact => "impact",
            Kind::Electromagnet => "electromagnet",
        }
    }
}

/// What a unit is, when that is more than its target: the setting of a convergence point, the
/// speeds of an impact, the voltage of an electromagnet shot or fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Case {
    /// A step as a fraction of the stability limit, with an integrator.
    Step {
        /// The integrator.
        scheme: Scheme,
        /// dt over the limit.
        fraction: f64,
    },
    /// A normal and shear stiffness (N/m) at the scenario's step policy, with its integrator.
    Stiffness {
        /// The stiffness (N/m).
        stiffness: f64,
        /// The integrator.
        scheme: Scheme,
    },
    /// An impact with a tangential speed (m/s) and a spin (rad/s).
    Impact {
        /// Tangential speed (m/s).
        tangential: f64,
        /// Spin (rad/s).
        spin: f64,
    },
    /// An electromagnet shot at this voltage (V).
    Shot {
        /// The voltage (V).
        voltage: f64,
    },
    /// A force fitted to the tracked trajectory of a shot at this voltage (V).
    FitForce {
        /// The voltage (V).
        voltage: f64,
    },
    /// The magnet constant fitted to the force fits.
    FitC,
}

impl Case {
    /// The name in the `case` column.
    pub fn name(&self) -> &'static str {
        match self {
            Case::Step { .. } => "step",
            Case::Stiffness { .. } => "stiffness",
            Case::Impact { .. } => "impact",
            Case::Shot { .. } => "shot",
            Case::FitForce { .. } => "fit_force",
            Case::FitC => "fit_c",
        }
    }

    fn scheme(&self) -> Option<Scheme> {
        match self {
            Case::Step { scheme, .. } | Case::Stiffness { scheme, .. } => Some(*scheme),
            _ => None,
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
}

impl Observed {
    /// The name in the `outcome` column.
    pub fn name(self) -> &'static str {
        match self {
            Observed::Below => "below",
            Observed::Near => "near",
            Observed::Moved => "moved",
            Observed::Rocked => "rocked",
        }
    }

    fn parse(text: &str) -> Option<Observed> {
        Some(match text {
            "below" => Observed::Below,
            "near" => Observed::Near,
            "moved" => Observed::Moved,
            "rocked" => Observed::Rocked,
            _ => return None,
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
    /// A fitted magnet constant c of F = c V² (N/V²), and its 95 % confidence interval.
    pub c: Option<(f64, (f64, f64))>,
    /// Wall-clock time of this row (s).
    pub wall_s: f64,
    /// Free text.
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

impl Row {
    /// The row's cells, in the order of [`COLUMNS`].
    pub fn cells(&self) -> Vec<String> {
        let (id, m) = (&self.id, &self.m);
        let case = id.case.as_ref();
        let pick = |f: fn(&Case) -> Option<f64>| number(case.and_then(f));
        let c = m.c;
        vec![
            id.study.clone(),
            id.kind.name().into(),
            id.engine.name().into(),
            case.map_or("", Case::name).into(),
            id.target.map(|t| t.label()).unwrap_or_default(),
            number(id.target.map(|t| t.theory_lambda())),
            m.outcome.map_or("", Observed::name).into(),
            number(m.f_over_w),
            number(m.t_s),
            number(m.t_norm),
            number(m.i_norm),
            number(m.lambda_reached),
            m.pockets.map(|p| p.to_string()).unwrap_or_default(),
            m.converged.to_string(),
            m.runs.to_string(),
            number(m.dt_s),
            number(m.error),
            case.and_then(Case::scheme)
                .map(|s| format!("{s:?}"))
                .unwrap_or_default(),
            pick(|c| match c {
                Case::Step { fraction, .. } => Some(*fraction),
                _ => None,
            }),
            pick(|c| match c {
                Case::Stiffness { stiffness, .. } => Some(*stiffness),
                _ => None,
            }),
            pick(|c| match c {
                Case::Impact { tangential, .. } => Some(*tangential),
                _ => None,
            }),
            pick(|c| match c {
                Case::Impact { spin, .. } => Some(*spin),
                _ => None,
            }),
            pick(|c| match c {
                Case::Shot { voltage } | Case::FitForce { voltage } => Some(*voltage),
                _ => None,
            }),
            number(c.map(|c| c.0)),
            number(c.map(|c| c.1.0)),
            number(c.map(|c| c.1.1)),
            format!("{:.6}", m.wall_s),
            id.key.clone(),
            m.note.clone(),
        ]
    }

    /// The CSV line (no newline), quoted where a cell needs it.
    pub fn to_csv(&self) -> String {
        csv_line(&self.cells())
    }
}

/// One CSV record of `cells` (no newline), quoted where a cell needs it.
fn csv_line(cells: &[String]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(vec![]);
    // Writing to memory cannot fail.
    let _ = w.write_record(cells);
    let mut bytes = w.into_inner().unwrap_or_default();
    bytes.pop();
    String::from_utf8(bytes).unwrap_or_default()
}

/// A row read back from `results.csv` when resuming: its study and key, and the measured
/// values as written. The identity is the study's to give again ([`Stored::row`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Stored {
    /// Study name.
    pub study: String,
    /// Unit key.
    pub key: String,
    /// The line as written.
    pub line: String,
    measured: Measured,
}

impl Stored {
    /// Reads one record of `results.csv` (its cells in the order of [`COLUMNS`]); `None` for one
    /// that is not a whole row (a line cut by an interruption).
    pub fn from_cells(cells: &[&str]) -> Option<Stored> {
        if cells.len() != COLUMNS.len() {
            return None;
        }
        let col = |name: &str| -> &str {
            let i = COLUMNS.iter().position(|c| *c == name).expect("a column");
            cells[i]
        };
        let f = |name: &str| -> Option<Option<f64>> {
            let s = col(name);
            if s.is_empty() {
                Some(None)
            } else {
                s.parse::<f64>().ok().map(Some)
            }
        };
        let pockets = match col("pockets") {
            "" => None,
            p => Some(p.parse().ok()?),
        };
        let outcome = match col("outcome") {
            "" => None,
            o => Some(Observed::parse(o)?),
        };
        let c = match (f("c_n_v2")?, f("c_ci95_lo_n_v2")?, f("c_ci95_hi_n_v2")?) {
            (Some(c), Some(lo), Some(hi)) => Some((c, (lo, hi))),
            _ => None,
        };
        Some(Stored {
            study: col("study").into(),
            key: col("key").into(),
            line: csv_line(&cells.iter().map(|c| c.to_string()).collect::<Vec<_>>()),
            measured: Measured {
                outcome,
                f_over_w: f("f_over_w")?,
                t_s: f("t_s")?,
                t_norm: f("t_norm")?,
                i_norm: f("i_norm")?,
                lambda_reached: f("lambda_reached")?,
                pockets,
                converged: col("converged").parse().ok()?,
                runs: col("runs").parse().ok()?,
                dt_s: f("dt_s")?,
                error: f("error")?,
                c,
                wall_s: col("wall_s").parse().ok()?,
                note: col("note").into(),
            },
        })
    }

    /// Parses a line written by [`Row::to_csv`] (a test's convenience; files are read whole).
    pub fn parse(line: &str) -> Option<Stored> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes());
        let record = r.records().next()?.ok()?;
        Stored::from_cells(&record.iter().collect::<Vec<_>>())
    }

    /// The row of unit `id`: the values as stored, the identity as the study gives it.
    pub fn row(&self, id: Id) -> Row {
        Row {
            id,
            m: self.measured.clone(),
        }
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

/// The whole rows of a `results.csv` being resumed.
fn read_rows(path: &Path) -> Result<Vec<Stored>, RunnerError> {
    let mut bytes = std::fs::read(path).map_err(|source| RunnerError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // Every row is written with its newline in one flushed write: a last line without one was
    // cut by an interruption.
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    bytes.truncate(whole);
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let columns = reader
        .byte_headers()
        .map(|h| {
            h.iter()
                .map(|c| String::from_utf8_lossy(c).into_owned())
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    if columns != COLUMNS {
        return Err(RunnerError::Resume {
            path: path.to_path_buf(),
            message: format!(
                "its columns are not this version's ({} columns, expected {}: {}); start afresh with --force",
                columns.len(),
                COLUMNS.len(),
                COLUMNS.join(",")
            ),
        });
    }
    let mut done = vec![];
    for record in reader.byte_records() {
        // A record that cannot be read, is not UTF-8 or is not a whole row can only be the line
        // an interruption cut (every earlier one was flushed whole): it is dropped.
        let Ok(record) = record else { break };
        let Ok(cells) = record
            .iter()
            .map(std::str::from_utf8)
            .collect::<Result<Vec<&str>, _>>()
        else {
            break;
        };
        match Stored::from_cells(&cells) {
            Some(row) => done.push(row),
            None => break,
        }
    }
    Ok(done)
}

impl ResultsFile {
    /// Opens (or creates with its header) the file; with `resume`, the rows already there are
    /// kept and reported by [`ResultsFile::find`], else the file is started afresh. A resumed
    /// file must have this version's columns; a last line cut by an interruption (also inside a
    /// multi-byte character) is dropped, and its unit is done again.
    pub fn open(path: &Path, resume: bool) -> Result<Self, RunnerError> {
        let io = |e: std::io::Error| RunnerError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        let done = if path.exists() && resume {
            read_rows(path)?
        } else {
            vec![]
        };
        // Rewrite the file (without a torn last line) through a temporary and a rename.
        let mut text = header();
        text.push('\n');
        for r in &done {
            text.push_str(&r.line);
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

    fn id(target: Option<Level>, case: Option<Case>) -> Id {
        Id {
            study: "s".into(),
            kind: Kind::Threshold,
            engine: Engine::Dem,
            target,
            case,
            key: "k1".into(),
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("entrain-results-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("results.csv")
    }

    fn row() -> Row {
        Row {
            id: id(Some(Level::Lambda(0.27)), None),
            m: Measured {
                outcome: Some(Observed::Moved),
                f_over_w: Some(1.5),
                t_s: Some(2e-3),
                t_norm: Some(0.05),
                i_norm: Some(0.075),
                pockets: Some(1),
                converged: true,
                runs: 12,
                dt_s: Some(4e-7),
                c: Some((1.2e-3, (1.1e-3, 1.3e-3))),
                wall_s: 0.25,
                note: "a, \"quoted\" b".into(),
                ..Measured::default()
            },
        }
    }

    /// A row written and read back is the same row, its note (commas, quotes) kept; a line cut
    /// by an interruption — even inside a multi-byte character — is dropped on resume.
    #[test]
    fn rows_round_trip_and_a_torn_line_is_dropped_on_resume() {
        let path = temp("torn");
        let row = row();
        for torn in [
            &b"s,threshold,dem,,lambda=1,2.0"[..],
            "s,threshold,dem,shot,V²".as_bytes()[..23].as_ref(),
        ] {
            {
                let mut f = ResultsFile::open(&path, false).unwrap();
                f.append(&row).unwrap();
            }
            std::fs::OpenOptions::new()
                .append(true)
                .open(&path)
                .unwrap()
                .write_all(torn)
                .unwrap();
            let f = ResultsFile::open(&path, true).unwrap();
            assert_eq!(f.done().len(), 1);
            let back = f.find("s", "k1").unwrap().row(row.id.clone());
            assert_eq!(back, row);
            let text = std::fs::read_to_string(&path).unwrap();
            assert_eq!(text.lines().count(), 2, "{text}");
        }
        std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    }

    /// A file of another version's columns is refused on resume, naming the file.
    #[test]
    fn another_versions_file_is_refused() {
        let path = temp("version");
        std::fs::write(&path, "study,engine,level\ns,dem,crest\n").unwrap();
        let e = ResultsFile::open(&path, true).unwrap_err().to_string();
        assert!(e.contains("results.csv") && e.contains("columns"), "{e}");
        std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    }

    /// Target, outcome and case each have their column; "not computed" is an empty cell.
    #[test]
    fn target_outcome_and_case_have_their_own_columns() {
        let col = |r: &Row, name: &str| {
            r.cells()[COLUMNS.iter().position(|c| *c == name).unwrap()].clone()
        };
        let mut r = row();
        r.id.target = Some(Level::Pockets {
            k: 3,
            theory_lambda: 3.7,
        });
        r.m.pockets = None;
        assert_eq!(
            (col(&r, "target"), col(&r, "target_lambda")),
            ("pockets=3".into(), "3.7e0".into())
        );
        assert_eq!(
            (col(&r, "outcome"), col(&r, "pockets")),
            ("moved".into(), String::new())
        );
        r.id.case = Some(Case::Stiffness {
            stiffness: 1e6,
            scheme: Scheme::VelocityVerlet,
        });
        assert_eq!(col(&r, "case"), "stiffness");
        assert_eq!(
            (col(&r, "stiffness_n_m"), col(&r, "scheme")),
            ("1e6".into(), "VelocityVerlet".into())
        );
        r.id.case = Some(Case::Shot { voltage: 7.25 });
        assert_eq!(
            (col(&r, "case"), col(&r, "voltage_v")),
            ("shot".into(), "7.25e0".into())
        );
        assert_eq!(col(&r, "c_ci95_hi_n_v2"), "1.3e-3");
        assert_eq!(r.cells().len(), COLUMNS.len());
    }
}
