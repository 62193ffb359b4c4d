//! The Distribution study's files, in `<out>/distribution/`: `<name>_pockets.csv` (one row per
//! pocket, flow and level × force), `<name>_rejected.csv` (what was not studied, by reason) and
//! `<name>_summary.csv` (statistics per sorting and grain ratio, and per level and force). The
//! `sorting` column is empty for a study without sortings (the bed as written). Columns are in
//! `docs/beds.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::sample::{Reason, Stats};
use super::{DistributionSpec, Evaluated};
use crate::RunnerError;
use crate::results::write_atomic;

/// Columns of the pockets file.
pub const POCKET_COLUMNS: &str = "seed,sorting,grain_ratio,grain_diameter_m,flow,pocket,support_1,support_2,support_3,rest_x_m,rest_y_m,rest_z_m,downstream,pivot_pair,theta0_deg,r_over_d,m_mod_over_m,static_f_over_w,level,target_lambda,f_over_w,t_norm,i_norm";
/// Columns of the rejections file.
pub const REJECTED_COLUMNS: &str = "seed,sorting,grain_ratio,stage,reason,count,example";
/// Columns of the summary file.
pub const SUMMARY_COLUMNS: &str =
    "sorting,grain_ratio,quantity,level,f_over_w,n,infinite,mean,std,q10,q25,q50,q75,q90";

/// A number in the files: shortest round-trip form; `inf` for +∞.
fn num(x: f64) -> String {
    if x.is_infinite() {
        "inf".into()
    } else if x.is_nan() {
        String::new()
    } else {
        format!("{x:e}")
    }
}

/// A text cell: quoted when it holds a comma or a quote.
fn text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// The path of one of the study's files.
pub fn path(dir: &Path, name: &str, what: &str) -> PathBuf {
    dir.join(format!("{name}_{what}.csv"))
}

/// The `sorting` cell of sorting `s`: empty without sortings.
fn sorting(spec: &DistributionSpec, s: usize) -> String {
    spec.sortings.as_ref().map_or(String::new(), |v| num(v[s]))
}

/// Writes the three files; returns them.
pub fn write(
    dir: &Path,
    spec: &DistributionSpec,
    ev: &Evaluated,
) -> Result<Vec<PathBuf>, RunnerError> {
    let files = [
        (path(dir, &spec.name, "pockets"), pockets(spec, ev)),
        (path(dir, &spec.name, "rejected"), rejected(spec, ev)),
        (path(dir, &spec.name, "summary"), summary(spec, ev)),
    ];
    let mut out = vec![];
    for (p, body) in files {
        write_atomic(&p, body.as_bytes())?;
        out.push(p);
    }
    Ok(out)
}

/// The pockets file's text.
pub fn pockets(spec: &DistributionSpec, ev: &Evaluated) -> String {
    let mut s = String::with_capacity(64 + ev.rows().count() * 260);
    s.push_str(POCKET_COLUMNS);
    s.push('\n');
    let nf = spec.f_over_w.len();
    for p in ev.rows() {
        let ratio = spec.grain_ratios[p.ratio];
        let pair: Vec<String> = p.pivot_pair.iter().map(|i| i.to_string()).collect();
        let head = format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.seed,
            sorting(spec, p.sorting),
            num(ratio),
            num(ratio * ev.mean_diameter),
            p.flow,
            p.pocket,
            p.supports[0],
            p.supports[1],
            p.supports[2],
            num(p.rest[0]),
            num(p.rest[1]),
            num(p.rest[2]),
            p.downstream,
            pair.join(" "),
            num(p.theta0.to_degrees()),
            num(p.r_over_d),
            num(p.m_mod_over_m),
            num(p.static_f_over_w),
        );
        for (l, level) in spec.levels.iter().enumerate() {
            for (f, &fw) in spec.f_over_w.iter().enumerate() {
                let (t, i) = p.critical[l * nf + f].map_or((f64::INFINITY, f64::INFINITY), |c| c);
                let _ = writeln!(
                    s,
                    "{head},{},{},{},{},{}",
                    level.label(),
                    num(level.theory_lambda()),
                    num(fw),
                    num(t),
                    num(i)
                );
            }
        }
    }
    s
}

/// The rejections file's text: per bed, the candidate triples that are not pockets (stage
/// `triple`) and the pockets × flows not studied (stage `pocket`), by reason.
pub fn rejected(spec: &DistributionSpec, ev: &Evaluated) -> String {
    let mut s = String::from(REJECTED_COLUMNS);
    s.push('\n');
    for (&(k, so, r), res) in ev.units.iter().zip(&ev.results) {
        let ratio = format!("{},{}", sorting(spec, so), num(spec.grain_ratios[r]));
        let c = res.census;
        for (reason, n) in [
            ("falls_through", c.falls_through),
            ("not_on_three", c.not_on_three),
            ("blocked", c.blocked),
        ] {
            let _ = writeln!(s, "{k},{ratio},triple,{reason},{n},");
        }
        for reason in Reason::ALL {
            let (n, example) = res
                .rejected
                .iter()
                .find(|(x, _, _)| *x == reason)
                .map_or((0, ""), |(_, n, m)| (*n, m.as_str()));
            let _ = writeln!(
                s,
                "{k},{ratio},pocket,{},{n},{}",
                reason.name(),
                text(example)
            );
        }
    }
    s
}

/// Totals over every bed of one sorting and ratio: candidate triples and their rejections,
/// pockets found, pockets × flows rejected by reason, and pockets × flows studied.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Totals {
    /// Candidate triples examined.
    pub candidates: usize,
    /// Triples the grain falls through.
    pub falls_through: usize,
    /// Triples without a stable three-point support.
    pub not_on_three: usize,
    /// Triples where the grain would overlap a fourth sphere.
    pub blocked: usize,
    /// Pockets found in the region.
    pub pockets: usize,
    /// Pockets × flows not studied, by reason, in [`Reason::ALL`]'s order.
    pub rejected: [usize; 4],
    /// Pockets × flows studied.
    pub studied: usize,
}

/// The totals of sorting `s` and ratio `r`.
pub fn totals(ev: &Evaluated, (s, r): (usize, usize)) -> Totals {
    let mut t = Totals::default();
    for (&(_, ss, rr), res) in ev.units.iter().zip(&ev.results) {
        if (ss, rr) != (s, r) {
            continue;
        }
        t.candidates += res.census.candidates;
        t.falls_through += res.census.falls_through;
        t.not_on_three += res.census.not_on_three;
        t.blocked += res.census.blocked;
        t.pockets += res.pockets;
        t.studied += res.rows.len();
        for (reason, n, _) in &res.rejected {
            if let Some(i) = Reason::ALL.iter().position(|x| x == reason) {
                t.rejected[i] += n;
            }
        }
    }
    t
}

/// The summary file's text.
pub fn summary(spec: &DistributionSpec, ev: &Evaluated) -> String {
    let mut s = String::from(SUMMARY_COLUMNS);
    s.push('\n');
    let line = |s: &mut String, class: &str, q: &str, level: &str, f: Option<f64>, st: Stats| {
        let _ = writeln!(
            s,
            "{class},{q},{level},{},{},{},{},{},{},{},{},{},{}",
            f.map(num).unwrap_or_default(),
            st.n,
            st.infinite,
            num(st.mean),
            num(st.std),
            num(st.q[0]),
            num(st.q[1]),
            num(st.q[2]),
            num(st.q[3]),
            num(st.q[4]),
        );
    };
    for (so, r) in spec.classes() {
        let ratio = format!("{},{}", sorting(spec, so), num(spec.grain_ratios[r]));
        let ratio = ratio.as_str();
        let of = |g: fn(&super::PocketRow) -> f64| -> Stats {
            Stats::of(
                &ev.rows()
                    .filter(|p| p.sorting == so && p.ratio == r)
                    .map(g)
                    .collect::<Vec<_>>(),
            )
        };
        // The sorting the beds reached (one value a bed), next to the one asked for.
        let surface: Vec<f64> = ev
            .units
            .iter()
            .zip(&ev.results)
            .filter(|(u, _)| (u.1, u.2) == (so, r))
            .map(|(_, res)| res.surface_sigma_ln_d)
            .collect();
        line(
            &mut s,
            ratio,
            "surface_sigma_ln_d",
            "",
            None,
            Stats::of(&surface),
        );
        line(
            &mut s,
            ratio,
            "theta0_deg",
            "",
            None,
            of(|p| p.theta0.to_degrees()),
        );
        line(&mut s, ratio, "r_over_d", "", None, of(|p| p.r_over_d));
        line(
            &mut s,
            ratio,
            "m_mod_over_m",
            "",
            None,
            of(|p| p.m_mod_over_m),
        );
        line(
            &mut s,
            ratio,
            "static_f_over_w",
            "",
            None,
            of(|p| p.static_f_over_w),
        );
        for (l, level) in spec.levels.iter().enumerate() {
            for (f, &fw) in spec.f_over_w.iter().enumerate() {
                let t = spec.durations(ev, (so, r), l, f);
                let i: Vec<f64> = t
                    .iter()
                    .map(|&x| x * fw * crate::units::impulse_fraction(ev.shape))
                    .collect();
                line(
                    &mut s,
                    ratio,
                    "t_norm",
                    &level.label(),
                    Some(fw),
                    Stats::of(&t),
                );
                line(
                    &mut s,
                    ratio,
                    "i_norm",
                    &level.label(),
                    Some(fw),
                    Stats::of(&i),
                );
            }
        }
    }
    s
}
