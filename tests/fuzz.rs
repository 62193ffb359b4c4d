//! Mutation fuzzing of the shipped inputs (issue 17): seeded token-level mutants of every
//! scenario, bed and law file go through `entrain check`, and a sample of the accepted ones
//! through `entrain run`. For each: exit 0 or a clean error (exit 1 or 2 with an `error:`
//! line), no panic, no death by a signal, no hang past its time limit, and nothing written
//! outside the output folder. `ENTRAIN_FUZZ_MUTANTS` (default 2000) and `ENTRAIN_FUZZ_SEED`
//! (default 17) set the campaign; a failure prints the mutant's file to reproduce it with.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use entrain_base::random::{Stream, Xoshiro256};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A RON text cut into tokens: numbers, identifiers, strings, single characters, spaces.
fn tokens(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = vec![];
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        if c == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                i += if chars[i] == '\\' { 2 } else { 1 };
            }
            i = (i + 1).min(chars.len());
        } else if c.is_ascii_digit()
            || (c == '-' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            i += 1;
            while i < chars.len()
                && (chars[i].is_ascii_alphanumeric() || matches!(chars[i], '.' | '-' | '+'))
            {
                i += 1;
            }
        } else if c.is_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
        } else if c.is_whitespace() {
            while i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            }
        } else {
            i += 1;
        }
        out.push(chars[start..i].iter().collect());
    }
    out
}

const NUMBERS: [&str; 16] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "4294967296",
    "16.0",
    "NaN",
    "inf",
    "1e12",
    "0.5",
    "-0.0",
    "18446744073709551616",
    "1e-300",
    "3",
    "100000",
];
const PUNCT: [&str; 9] = [",", ")", "(", "[", "]", ":", "\"", "0", "Some("];

fn pick<'a>(rng: &mut Xoshiro256, items: &'a [String]) -> &'a String {
    &items[(rng.next_u64() % items.len() as u64) as usize]
}

/// One mutant of `text`: one to three edits of its tokens.
fn mutate(text: &str, rng: &mut Xoshiro256) -> String {
    let mut t = tokens(text);
    let meaningful: Vec<usize> = (0..t.len()).filter(|&i| !t[i].trim().is_empty()).collect();
    let idents: Vec<String> = t
        .iter()
        .filter(|s| s.chars().next().is_some_and(char::is_alphabetic))
        .cloned()
        .collect();
    for _ in 0..1 + rng.next_u64() % 3 {
        let i = meaningful[(rng.next_u64() % meaningful.len() as u64) as usize];
        match rng.next_u64() % 7 {
            0 | 1 => {
                if t[i]
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit() || c == '-')
                {
                    t[i] = NUMBERS[(rng.next_u64() % NUMBERS.len() as u64) as usize].into();
                } else {
                    let n: Vec<usize> = meaningful
                        .iter()
                        .copied()
                        .filter(|&k| t[k].chars().next().is_some_and(|c| c.is_ascii_digit()))
                        .collect();
                    if let Some(&k) = n.get((rng.next_u64() % n.len().max(1) as u64) as usize) {
                        t[k] = NUMBERS[(rng.next_u64() % NUMBERS.len() as u64) as usize].into();
                    }
                }
            }
            2 => t[i] = String::new(),
            3 => t[i] = format!("{}{}", t[i], t[i]),
            4 => {
                let j = meaningful[(rng.next_u64() % meaningful.len() as u64) as usize];
                t.swap(i, j);
            }
            5 if !idents.is_empty() => t[i] = pick(rng, &idents).clone(),
            _ => t[i] = PUNCT[(rng.next_u64() % PUNCT.len() as u64) as usize].into(),
        }
    }
    let mut out = t.concat();
    if rng.next_u64() % 20 == 0 {
        let cut = (rng.next_u64() % out.len().max(1) as u64) as usize;
        out = out.chars().take(cut).collect();
    }
    out
}

/// How one input ended.
#[derive(Debug)]
enum End {
    Exit(i32, String, String),
    Signal,
    Hang,
}

fn run(args: &[&str], cwd: &Path, limit: Duration) -> End {
    let mut child = Command::new(env!("CARGO_BIN_EXE_entrain"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let out = child.wait_with_output().unwrap();
            let (o, e) = (
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
            return match status.code() {
                Some(c) => End::Exit(c, o, e),
                None => End::Signal,
            };
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return End::Hang;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Whether an ending is a clean one.
fn clean(end: &End) -> Result<(), String> {
    match end {
        End::Exit(0, _, e) if !e.contains("panicked") => Ok(()),
        End::Exit(1 | 2, _, e) if e.starts_with("error: ") && !e.contains("panicked") => Ok(()),
        other => Err(format!("{other:?}")),
    }
}

/// Every file below `dir`, but those below `skip`.
fn files(dir: &Path, skip: &Path) -> Vec<PathBuf> {
    let mut out = vec![];
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.starts_with(skip) {
                continue;
            }
            if p.is_dir() {
                out.extend(files(&p, skip));
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// One input to mutate: its name, its text and, for a bed or law file, the scenario (name and
/// text) that reads it.
type Input = (String, String, Option<(String, String)>);

/// The inputs: each shipped scenario with its law and bed paths made absolute, and each bed and
/// law file under a scenario that uses it.
fn inputs() -> Vec<Input> {
    let s = root().join("scenarios");
    let absolute = |text: &str| {
        text.replace(
            "Path(\"contacts/",
            &format!("Path(\"{}/contacts/", s.display()),
        )
        .replace("Path(\"beds/", &format!("Path(\"{}/beds/", s.display()))
        .replace("Some(\"../out/paper\")", "None")
        // The Tracked study's example tracks, so that its mutants reach the CSV reader and
        // the fits rather than stopping at a missing file.
        .replace(
            "file: \"data/tracked/",
            &format!("file: \"{}/data/tracked/", s.display()),
        )
    };
    let mut out = vec![];
    let mut names: Vec<PathBuf> = std::fs::read_dir(&s)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    names.sort();
    for p in names {
        let text = std::fs::read_to_string(&p).unwrap();
        out.push((p.display().to_string(), absolute(&text), None));
    }
    let host = absolute(&std::fs::read_to_string(s.join("tutorial.ron")).unwrap())
        .replace("vtk: true", "vtk: false");
    for dir in ["beds", "contacts"] {
        let mut part: Vec<PathBuf> = std::fs::read_dir(s.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        part.sort();
        for p in part {
            let text = std::fs::read_to_string(&p).unwrap();
            out.push((
                p.display().to_string(),
                host.clone(),
                Some((dir.to_string(), text)),
            ));
        }
    }
    out
}

#[test]
fn mutants_of_the_shipped_inputs_end_cleanly() {
    let mutants: usize = std::env::var("ENTRAIN_FUZZ_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let seed: u64 = std::env::var("ENTRAIN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(17);
    let inputs = inputs();
    let work = entrain_base::scratch::Scratch::new("fuzz");
    let start = Instant::now();
    let threads = 2;
    let failures: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (inputs, work) = (&inputs, &work);
                scope.spawn(move || {
                    let mut rng = Xoshiro256::new(seed.wrapping_add(t as u64));
                    let dir = work.join(format!("t{t}"));
                    std::fs::create_dir_all(&dir).unwrap();
                    let (mut failures, mut accepted, mut ran) = (vec![], 0, 0);
                    for k in (t..mutants).step_by(threads) {
                        let (name, scenario, part) = &inputs[k % inputs.len()];
                        let case = dir.join(format!("m{k}"));
                        std::fs::create_dir_all(&case).unwrap();
                        let file = case.join("s.ron");
                        let text = match part {
                            None => mutate(scenario, &mut rng),
                            Some((dir_name, part_text)) => {
                                let mutated = mutate(part_text, &mut rng);
                                let p = case.join("part.ron");
                                std::fs::write(&p, mutated).unwrap();
                                if dir_name == "beds" {
                                    replace_bed(scenario, &p)
                                } else {
                                    scenario.replace(
                                        &format!(
                                            "{}/contacts/table1.ron",
                                            root().join("scenarios").display()
                                        ),
                                        &p.display().to_string(),
                                    )
                                }
                            }
                        };
                        std::fs::write(&file, &text).unwrap();
                        let end = run(&["check", "s.ron"], &case, Duration::from_secs(10));
                        if let Err(why) = clean(&end) {
                            failures.push(format!(
                                "check of a mutant of {name} ({}): {why}",
                                file.display()
                            ));
                            continue;
                        }
                        let End::Exit(0, stdout, _) = &end else {
                            std::fs::remove_dir_all(&case).ok();
                            continue;
                        };
                        accepted += 1;
                        // A sample of the accepted ones is run, those small enough to be quick.
                        if ran < 10 && small(stdout) {
                            ran += 1;
                            let out = case.join("out");
                            let before = files(&case, &out);
                            let end = run(
                                &["run", "s.ron", "--out", "out", "--quiet", "--threads", "1"],
                                &case,
                                Duration::from_secs(120),
                            );
                            if let Err(why) = clean(&end) {
                                failures.push(format!(
                                    "run of a mutant of {name} ({}): {why}",
                                    file.display()
                                ));
                                continue;
                            }
                            let after = files(&case, &out);
                            if after != before {
                                failures.push(format!(
                                    "run of {} wrote outside its output folder: {after:?}",
                                    file.display()
                                ));
                                continue;
                            }
                        }
                        std::fs::remove_dir_all(&case).ok();
                    }
                    (failures, accepted, ran)
                })
            })
            .collect();
        let mut all = vec![];
        let (mut accepted, mut ran) = (0, 0);
        for h in handles {
            let (f, a, r) = h.join().unwrap();
            all.extend(f);
            accepted += a;
            ran += r;
        }
        eprintln!(
            "{mutants} mutants of {} inputs in {:.1} s: {accepted} accepted by check, {ran} run",
            inputs.len(),
            start.elapsed().as_secs_f64()
        );
        all
    });
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    std::fs::remove_dir_all(&work).ok();
}

/// The scenario with its bed replaced by the file `bed`.
fn replace_bed(scenario: &str, bed: &Path) -> String {
    let start = scenario
        .find("bed: Inline((")
        .expect("the tutorial's inline bed");
    let end = scenario[start..].find(")),").expect("its end") + start + 3;
    format!(
        "{}bed: Path(\"{}\"),{}",
        &scenario[..start],
        bed.display(),
        &scenario[end..]
    )
}

/// Whether `check`'s estimate says the run is short: at most 3e6 DEM steps and 200 files.
fn small(check: &str) -> bool {
    let line = check
        .lines()
        .find(|l| l.trim_start().starts_with("studies"))
        .unwrap_or("");
    let steps = line
        .split("≤ ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(0.0);
    let files = line
        .rsplit(", ")
        .next()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(0.0);
    steps <= 3e6 && files <= 200.0
}
