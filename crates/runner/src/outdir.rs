//! The output folder's own bookkeeping: a lock so that two runs never write one folder at once,
//! and `run.json`, the record of what wrote it (software, the resolved scenario with its law,
//! a fingerprint of the built bed), against which a resume is checked.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::RunnerError;
use crate::results::write_atomic;
use crate::scenario::Loaded;

/// The lock file's name inside the output folder.
pub const LOCK: &str = ".entrain.lock";
/// The run record's name inside the output folder.
pub const RECORD: &str = "run.json";

/// A held lock on an output folder; released (the file removed) when dropped.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` is an entrain run still alive. Where `/proc` is not there to ask, it
/// is taken as alive (the message then says how to remove the lock).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if !proc.is_dir() {
        return true;
    }
    std::fs::read(proc.join(pid.to_string()).join("cmdline"))
        .is_ok_and(|cmd| String::from_utf8_lossy(&cmd).contains("entrain"))
}

/// Takes the lock of `out` (which exists): refused while another live run holds it; a lock
/// left by a run that is gone (killed) is taken over.
pub fn lock(out: &Path) -> Result<Lock, RunnerError> {
    let path = out.join(LOCK);
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                let _ = writeln!(f, "{}", std::process::id());
                let _ = f.sync_all();
                return Ok(Lock { path });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let held = std::fs::read_to_string(&path).unwrap_or_default();
                match held.trim().parse::<u32>() {
                    Ok(pid) if pid != std::process::id() && alive(pid) => {
                        return Err(RunnerError::Locked {
                            path: out.to_path_buf(),
                            pid,
                        });
                    }
                    // Stale (its run is gone) or unreadable: take it over.
                    _ => {
                        let _ = std::fs::remove_file(&path);
                    }
                }
            }
            Err(source) => return Err(RunnerError::Io { path, source }),
        }
    }
    Err(RunnerError::Locked {
        path: out.to_path_buf(),
        pid: 0,
    })
}

/// 64-bit FNV-1a (Fowler, Noll & Vo): a fingerprint that stays the same from build to build
/// and machine to machine (the standard library's hasher does not promise that).
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A fingerprint of the built bed: every fixed and mobile sphere's centre and radius to the
/// bit, the walls, the placed grain.
fn bed_fingerprint(loaded: &Loaded) -> String {
    let bed = &loaded.context.bed;
    let mut bytes: Vec<u8> = vec![];
    for s in [&bed.fixed, &bed.mobile] {
        for (c, r) in s.centres().iter().zip(s.radii()) {
            for x in [c.x, c.y, c.z, *r] {
                bytes.extend(x.to_bits().to_le_bytes());
            }
        }
    }
    bytes.extend(format!("{:?}", bed.walls).bytes());
    if let Some(p) = &bed.placement {
        for x in p.pocket.rest.to_array() {
            bytes.extend(x.to_bits().to_le_bytes());
        }
        bytes.extend(format!("{:?}", p.flow).bytes());
    }
    format!("{:016x}", fnv1a(bytes))
}

/// What wrote an output folder: the software, the scenario as resolved (overrides applied), its
/// law, the bed's fingerprint, and a fingerprint of them all.
pub fn record(loaded: &Loaded) -> serde_json::Value {
    let body = serde_json::json!({
        "scenario": serde_json::to_value(&loaded.scenario).unwrap_or(serde_json::Value::Null),
        "law": serde_json::to_value(loaded.context.law).unwrap_or(serde_json::Value::Null),
        "bed": bed_fingerprint(loaded),
    });
    let hash = format!("{:016x}", fnv1a(body.to_string().into_bytes()));
    serde_json::json!({
        "software": {
            "version": env!("CARGO_PKG_VERSION"),
            "commit": env!("ENTRAIN_COMMIT"),
        },
        "hash": hash,
        "resolved": body,
    })
}

/// Writes the record of `loaded` into `out`.
pub fn write_record(out: &Path, loaded: &Loaded) -> Result<PathBuf, RunnerError> {
    let path = out.join(RECORD);
    let text = serde_json::to_string_pretty(&record(loaded)).unwrap_or_default();
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// Checks that `out`'s record is that of `loaded` before a resume: the same software and the
/// same resolved scenario, law and bed; else says what differs.
pub fn check_resume(out: &Path, loaded: &Loaded) -> Result<(), RunnerError> {
    let path = out.join(RECORD);
    let refuse = |message: String| RunnerError::Resume {
        path: path.clone(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        refuse(format!(
            "no record of what wrote this folder ({e}); start afresh with --force"
        ))
    })?;
    let old: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        refuse(format!(
            "the record cannot be read ({e}); start afresh with --force"
        ))
    })?;
    let new = record(loaded);
    if old["software"] != new["software"] {
        return Err(refuse(format!(
            "it was written by entrain {} and this is {}; start afresh with --force",
            describe(&old["software"]),
            describe(&new["software"])
        )));
    }
    if old["hash"] != new["hash"] {
        let mut changes = vec![];
        diff(
            &old["resolved"],
            &new["resolved"],
            String::new(),
            &mut changes,
        );
        let shown: Vec<&str> = changes.iter().take(8).map(String::as_str).collect();
        let more = if changes.len() > 8 {
            format!(" and {} more", changes.len() - 8)
        } else {
            String::new()
        };
        return Err(refuse(format!(
            "the scenario changed since these results were written: {}{more}; resume with the scenario as it was, or start afresh with --force",
            shown.join("; ")
        )));
    }
    Ok(())
}

fn describe(software: &serde_json::Value) -> String {
    format!(
        "{} (commit {})",
        software["version"].as_str().unwrap_or("?"),
        software["commit"].as_str().unwrap_or("?")
    )
}

/// The paths where two JSON values differ, with the old and the new value.
fn diff(a: &serde_json::Value, b: &serde_json::Value, at: String, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                diff(
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    path,
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                diff(p, q, format!("{at}[{i}]"), out);
            }
        }
        (p, q) if p != q => {
            let short = |v: &Value| {
                let s = v.to_string();
                if s.len() > 60 {
                    format!(
                        "{}…",
                        &s[..s.char_indices().nth(57).map_or(s.len(), |c| c.0)]
                    )
                } else {
                    s
                }
            };
            out.push(format!("{at}: {} → {}", short(p), short(q)));
        }
        _ => {}
    }
}
