//! Makes `scenarios/data/gusts.csv`, the example flow record of `scenarios/record.ron`: 10 s
//! of water velocity at a grain, sampled at 500 Hz as an acoustic Doppler velocimeter would,
//! streamwise u = U (1 + i X), spanwise v = 0.5 i U Y and vertical w = 0.3 i U Z, with X, Y, Z
//! independent unit Ornstein–Uhlenbeck processes of integral time τ (the pivot crate's seeded
//! generator), rounded to 0.1 mm/s. Run:
//! `cargo run --release -p entrain-runner --example make_record > scenarios/data/gusts.csv`.

use entrain_pivot::TurbulentRecord;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // U = 0.25 m/s, i = 0.3, τ = 0.05 s: gusts a few tenths of a second long, the strongest
    // above the 8 mm quartz grain's threshold of about 0.37 m/s in water.
    let (mean, intensity, tau, dt, duration) = (0.25, 0.30, 0.05, 0.002, 10.0);
    let process = |seed: u64| {
        TurbulentRecord {
            mean_force: 1.0,
            intensity: 1.0,
            integral_time: tau,
            dt,
            duration,
            seed,
        }
        .fluctuation()
    };
    let (x, y, z) = (process(21)?, process(22)?, process(23)?);
    println!("t_s,u_m_s,v_m_s,w_m_s");
    for k in 0..x.len() {
        let u = mean * (1.0 + intensity * x[k]);
        let v = 0.5 * intensity * mean * y[k];
        let w = 0.3 * intensity * mean * z[k];
        println!("{:.3},{u:.4},{v:.4},{w:.4}", k as f64 * dt);
    }
    Ok(())
}
