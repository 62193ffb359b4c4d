//! What a record costs the DEM: the paper's pocket driven by a 10 s synthetic force record
//! (50 000 samples, interpolated at every step) against the same scene under a rectangular
//! push simulated for as long (the Run study), one after the other on one thread, so the ratio
//! of their costs per step is measured in one run. Prints ns per step for each, their ratio,
//! and µs of wall time per simulated millisecond of record. Run:
//! `cargo run --release -p entrain-runner --example record_cost`.

use entrain_runner::run::{RunOptions, run};
use entrain_runner::scenario::load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let dir = std::env::temp_dir().join(format!("entrain-record-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    // A record below the threshold (mean F/W 0.1, gusts to about 0.3): the grain rocks and stays,
    // so the drive is one run of the whole 10 s, as the push's is.
    let text = format!(
        r#"(
    name: "record-cost",
    density: 7850.0,
    law: Path("{root}/contacts/table1.ron"),
    bed: Path("{root}/beds/paper.ron"),
    control: (step: Auto(safety: 0.8)),
    outputs: (plots: false),
    studies: [
        Record((name: "record", engines: [Dem], after_tff: 1.0,
            record: Synthetic((mean_f_over_w: 0.1, intensity: 0.3, integral_time_s: 0.02,
                               duration_s: 10.0, dt_s: 0.0002, seed: 5)))),
        Run((name: "push", f_over_w: 0.1, t_norm: 247.6, duration_tff: 1.0, sample_tff: 1.0)),
    ],
)"#
    );
    let path = dir.join("scenario.ron");
    std::fs::write(&path, text)?;
    let loaded = load(&path)?;
    let options = RunOptions {
        out: Some(dir.join("out")),
        force: true,
        quiet: true,
        threads: 1,
        ..RunOptions::default()
    };
    run(&loaded, &options)?;
    let results = std::fs::read_to_string(dir.join("out/results.csv"))?;
    let mut reader = csv::Reader::from_reader(results.as_bytes());
    let header = reader.headers()?.clone();
    let col = |name: &str| header.iter().position(|h| h == name).expect("a column");
    let (case, wall, note, t_s, dt) = (
        col("case"),
        col("wall_s"),
        col("note"),
        col("t_s"),
        col("dt_s"),
    );
    let t_norm = col("t_norm");
    let (mut record, mut push) = (None, None);
    for r in reader.records() {
        let r = r?;
        match &r[case] {
            "drive" => {
                let steps: f64 = r[note].trim_end_matches(" steps").parse()?;
                record = Some((r[wall].parse::<f64>()?, steps));
            }
            "" if r[0] == *"push" => {
                // The push and one t_ff after it, as the record and its one t_ff after.
                let t: f64 = r[t_s].parse()?;
                let t_ff = t / r[t_norm].parse::<f64>()?;
                let steps = (t + t_ff) / r[dt].parse::<f64>()?;
                push = Some((r[wall].parse::<f64>()?, steps));
            }
            _ => {}
        }
    }
    let ((rw, rs), (pw, ps)) = (record.ok_or("no drive row")?, push.ok_or("no push row")?);
    let (rn, pn) = (1e9 * rw / rs, 1e9 * pw / ps);
    println!("record drive: {rs:.3e} steps in {rw:.2} s = {rn:.1} ns a step");
    println!("plain push:   {ps:.3e} steps in {pw:.2} s = {pn:.1} ns a step");
    println!("ratio record / push per step: {:.3}", rn / pn);
    println!("µs per simulated ms of record: {:.1}", 1e6 * rw / 1e4);
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
