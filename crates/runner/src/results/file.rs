//! `results.csv` on disk: appended row by row and flushed, read back on resume (a torn last line
//! dropped), written whole at the end through a temporary file and a rename.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::{COLUMNS, Confusion, Id, Measured, Observed, Row, csv_line};
use crate::RunnerError;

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
        let n = |name: &str| -> Option<Option<usize>> {
            match col(name) {
                "" => Some(None),
                s => s.parse().ok().map(Some),
            }
        };
        let confusion = match (
            n("events")?,
            n("hits")?,
            n("misses")?,
            n("false_alarms")?,
            n("correct_rejections")?,
        ) {
            (
                Some(events),
                Some(hits),
                Some(misses),
                Some(false_alarms),
                Some(correct_rejections),
            ) => Some(Confusion {
                events,
                hits,
                misses,
                false_alarms,
                correct_rejections,
            }),
            _ => None,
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
                confusion,
                entrainments: n("entrainments")?,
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
        // A fresh file, never through what is there (a link planted at the temporary's name
        // would otherwise be followed); the rename then replaces the name, not a link's target.
        match std::fs::remove_file(&tmp) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(e)),
            _ => {}
        }
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io)?;
        f.write_all(contents).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}
