//! The closed form (paper Eq. 5) against the exact rolling model, across F/W from just above the
//! static threshold to 100, for λ = 0.27, 1 and 3.7: one of the project's results.
//!
//! `cargo run --release -p entrain-pivot --example closed_vs_exact [OUT.csv]` (default: stdout).

use std::io::Write;

use entrain_pivot::{ClosedForm, Pivot, Pocket, Setting, force_levels};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³ assumed), flow normal to an edge.
    let pivot = Pivot::from_pocket(
        &Pocket::tetrahedral(0.008, 0.008)?,
        &Setting::horizontal(0.0, 7850.0)?,
    )?;
    let closed = ClosedForm::new(pivot);
    let levels = force_levels(pivot.static_threshold(), 100.0, 40);
    let rows = closed.compare_with_exact(&levels, &[0.27, 1.0, 3.7]);
    let mut out: Box<dyn Write> = match std::env::args().nth(1) {
        Some(path) => Box::new(std::io::BufWriter::new(std::fs::File::create(path)?)),
        None => Box::new(std::io::stdout().lock()),
    };
    writeln!(
        out,
        "lambda,f_over_w,t_closed_s,t_exact_s,t_norm_exact,i_norm_exact,relative_error"
    )?;
    for r in &rows {
        let n = pivot.normalize(r.f_over_w * pivot.weight, r.exact);
        writeln!(
            out,
            "{},{:.6},{:.9e},{:.9e},{:.6e},{:.6e},{:+.6e}",
            r.lambda, r.f_over_w, r.closed, r.exact, n.duration, n.impulse, r.relative_error
        )?;
    }
    out.flush()?;
    Ok(())
}
