//! The work of the Distribution study on one bed: every pocket of a seeded bed for one grain
//! size, in the chosen region, for each flow direction — its rolling geometry (through
//! [`entrain_bed::Placement::pivot`]), its static threshold and the exact model's critical
//! durations — or why it is not studied. Pure functions of their inputs: the same bed gives the
//! same rows bit for bit on any thread count (each pocket is computed alone, and rayon's ordered
//! `collect` puts them back in the pockets' order).

use entrain_bed::{Bed, BedSpec, Downstream, Flow, Placement, PlacementSpec, Pocket, PocketCensus};
use entrain_pivot::{Pivot, Pivoting, Shape};
use rayon::prelude::*;

use crate::RunnerError;
use crate::level::Level;
use crate::response::{Exact, Given};
use crate::search::threshold;
use crate::units::{Units, impulse_norm};

/// Why a pocket (for one flow direction) is not studied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reason {
    /// Two edges (or supports) of the pocket are equally near the flow asked for: no pivot is
    /// downstream (e.g. `PerpendicularToEdge(near_deg: 90)` on a `PlusY` pocket of a perfect
    /// layer).
    FlowAmbiguous,
    /// The grain rests on more than three supports and the flow leaves the triangle that
    /// stands for them through its inner edge (or leaves no edge at all).
    FlowInsidePocket,
    /// The grain at rest in the pocket would penetrate a wall.
    InWall,
    /// The rolling model refuses the pocket: a support would pull (no stable three-point
    /// support under gravity), the force cannot dislodge the grain, or the geometry is
    /// degenerate.
    PivotRefused,
}

impl Reason {
    /// Every reason, in the order of the reports.
    pub const ALL: [Reason; 4] = [
        Reason::FlowAmbiguous,
        Reason::FlowInsidePocket,
        Reason::InWall,
        Reason::PivotRefused,
    ];

    /// The name in the files.
    pub fn name(self) -> &'static str {
        match self {
            Reason::FlowAmbiguous => "flow_ambiguous",
            Reason::FlowInsidePocket => "flow_inside_pocket",
            Reason::InWall => "in_wall",
            Reason::PivotRefused => "pivot_refused",
        }
    }
}

/// One pocket for one flow: its geometry and the exact model's critical pulses.
#[derive(Debug, Clone, PartialEq)]
pub struct PocketRow {
    /// Seed index k of the bed (0 is the bed as written).
    pub seed: u32,
    /// Index into the study's sortings (0 without sortings).
    pub sorting: usize,
    /// Index into the study's grain ratios.
    pub ratio: usize,
    /// Index into the study's flows.
    pub flow: usize,
    /// Index of the pocket in the bed's pockets (in the region).
    pub pocket: usize,
    /// The three supports (indices into the bed's fixed spheres).
    pub supports: [usize; 3],
    /// The grain's resting centre (m).
    pub rest: [f64; 3],
    /// What the flow ray leaves the pocket's triangle through (bed crate): `edge` or `vertex`.
    pub downstream: &'static str,
    /// The supports the grain rolls over, by statics (the rolling model): two, or one.
    pub pivot_pair: Vec<usize>,
    /// θ0 (rad).
    pub theta0: f64,
    /// R, the radius of the centre's path about the pivot axis, over the grain diameter.
    pub r_over_d: f64,
    /// m_mod / m.
    pub m_mod_over_m: f64,
    /// The static threshold F/W.
    pub static_f_over_w: f64,
    /// For each level (outer) and force (inner): T/t_ff and I/(W t_ff) of the critical pulse;
    /// `None` when the force is not above the pocket's static threshold (no pulse entrains).
    pub critical: Vec<Option<(f64, f64)>>,
}

/// One bed's share of the study.
#[derive(Debug, Clone, Default)]
pub struct BedResult {
    /// The pockets studied, by flow then pocket.
    pub rows: Vec<PocketRow>,
    /// The candidate triples that are not pockets, and why (in the region).
    pub census: PocketCensus,
    /// Pockets (× flows) not studied, by reason, and one example message each.
    pub rejected: Vec<(Reason, usize, String)>,
    /// Pockets found in the region (before the flows).
    pub pockets: usize,
    /// The bed's sorting as built: the standard deviation of ln d over the fixed spheres that
    /// support a pocket found (n − 1; NaN with fewer than two) — the surface the grain sees,
    /// which the sorting asked for reaches only as far as the pieces' bounds let it.
    pub surface_sigma_ln_d: f64,
    /// How many fixed spheres support a pocket found.
    pub surface_spheres: usize,
}

/// What one bed is evaluated with.
#[derive(Debug, Clone, Copy)]
pub struct Setup<'a> {
    /// Grain density (kg/m³).
    pub density: f64,
    /// |g| (m/s²).
    pub gravity: f64,
    /// The pulse shape.
    pub shape: Shape,
    /// The flows.
    pub flows: &'a [Flow],
    /// The levels.
    pub levels: &'a [Level],
    /// The forces F/W.
    pub f_over_w: &'a [f64],
    /// The region pockets must rest in.
    pub region: Option<&'a entrain_bed::Region>,
}

/// The bed spec of seed `k`: every perturbation's and every poured piece's seed advanced by k
/// (wrapping), the placement dropped (the study places the grain in each pocket itself).
pub fn seeded(spec: &BedSpec, k: u32) -> BedSpec {
    let mut s = spec.clone();
    s.placement = None;
    for piece in &mut s.pieces {
        if let Some(p) = piece.perturb.as_mut() {
            p.seed = p.seed.wrapping_add(u64::from(k));
        }
        if let entrain_bed::PieceKind::Poured { seed, .. } = &mut piece.kind {
            *seed = seed.wrapping_add(u64::from(k));
        }
    }
    s
}

/// The bed spec with sorting `sigma` (the standard deviation of ln d): every piece with a
/// perturbed diameter gets `LogNormal(sigma)` about its nominal diameters inside the bounds
/// written for it — bounds a layer needs to keep its spheres apart, so they stay (a `Uniform`
/// whose bounds exclude the nominal diameter is then refused by the bed's validation, a
/// log-normal being centred on it) — and every poured piece a log-normal of its
/// distribution's median by number ([`entrain_bed::GrainSizes::median`]) truncated at e^{±3σ}
/// (a pour has no spacing to respect; ±3σ keeps 99.7 % of the untruncated draws). σ = 0 gives the
/// nominal diameters (the perturbation's diameter dropped; a pour of equal grains). An error
/// when no piece has random diameters: the sorting would change nothing.
pub fn sorted(spec: &BedSpec, sigma: f64) -> Result<BedSpec, String> {
    use entrain_bed::{DiameterDistribution as D, GrainSizes, PieceKind};
    let mut s = spec.clone();
    let mut changed = 0;
    for piece in &mut s.pieces {
        if let Some(p) = piece.perturb.as_mut() {
            if let Some(dist) = p.diameter {
                let (min, max) = match dist {
                    D::Uniform { min, max }
                    | D::Normal { min, max, .. }
                    | D::LogNormal { min, max, .. } => (min, max),
                };
                p.diameter = (sigma > 0.0).then_some(D::LogNormal { sigma, min, max });
                changed += 1;
            }
        }
        if let PieceKind::Poured { diameter, .. } = &mut piece.kind {
            let median = diameter.median();
            *diameter = if sigma > 0.0 {
                GrainSizes::LogNormal {
                    median,
                    sigma,
                    min: median * (-3.0 * sigma).exp(),
                    max: median * (3.0 * sigma).exp(),
                }
            } else {
                GrainSizes::Equal { diameter: median }
            };
            changed += 1;
        }
    }
    if changed == 0 {
        return Err("no piece of the bed has random diameters (a `perturb.diameter` or a `Poured` piece): a sorting would change nothing".into());
    }
    Ok(s)
}

/// The standard deviation of ln d (n − 1) over the fixed spheres that support one of
/// `pockets`, and how many they are; NaN with fewer than two.
pub fn surface_sorting(bed: &Bed, pockets: &[Pocket]) -> (f64, usize) {
    let mut ids: Vec<usize> = pockets.iter().flat_map(|p| p.supports).collect();
    ids.sort_unstable();
    ids.dedup();
    let radii = bed.fixed.radii();
    let ln: Vec<f64> = ids.iter().map(|&i| (2.0 * radii[i]).ln()).collect();
    let n = ln.len();
    if n < 2 {
        return (f64::NAN, n);
    }
    let mean = ln.iter().sum::<f64>() / n as f64;
    let var = ln.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (var.sqrt(), n)
}

/// The placement spec for a grain of `diameter` pushed along `flow`.
pub fn placement_spec(diameter: f64, flow: Flow) -> PlacementSpec {
    PlacementSpec {
        grain_diameter: diameter,
        pocket: entrain_bed::PocketChoice::Index(0),
        orientation: None,
        flow,
        pockets_downstream: 0,
    }
}

/// A pocket and flow placed and modelled, or why not.
pub fn model(
    bed: &Bed,
    pockets: &[Pocket],
    index: usize,
    spec: &PlacementSpec,
    setup: &Setup<'_>,
    chain: bool,
) -> Result<(Placement, Pivot), (Reason, String)> {
    use entrain_bed::BedError;
    let placement = bed
        .place_at(pockets, index, spec, chain)
        .map_err(|e| match e {
            BedError::AmbiguousFlow { .. } => (Reason::FlowAmbiguous, e.to_string()),
            BedError::GrainInWall { .. } => (Reason::InWall, e.to_string()),
            _ => (Reason::FlowInsidePocket, e.to_string()),
        })?;
    let pivot = placement
        .pivot(setup.density, setup.gravity)
        .map_err(|e| (Reason::PivotRefused, e.to_string()))?;
    if !(pivot.static_threshold().is_finite() && pivot.static_threshold() > 0.0) {
        return Err((
            Reason::PivotRefused,
            format!(
                "static threshold F/W = {} (the grain is not held by its pocket)",
                pivot.static_threshold()
            ),
        ));
    }
    Ok((placement, pivot))
}

/// The exact model's critical pulse for `level` at F/W = `f`: (T/t_ff, I/(W t_ff)), or `None`
/// below the pocket's static threshold or when no duration reaches the level.
pub fn critical(
    pivot: &Pivot,
    shape: Shape,
    level: &Level,
    f: f64,
) -> Result<Option<(f64, f64)>, RunnerError> {
    if f <= pivot.static_threshold() {
        return Ok(None);
    }
    let units = Units::of(pivot);
    let exact = Exact { pivot };
    // The exact model answers with its own root search to 1e-9 (the guess and tolerance are for
    // models without one). Its energy-integral quadrature (`entrain_pivot::reference`) is
    // faster for rectangular pulses but was seen to stall on some perturbed pockets near their
    // static threshold, so the integration is used throughout.
    let found = threshold(
        &exact,
        shape,
        level,
        Given::Force(units.force(f)),
        f64::NAN,
        1e-3,
    );
    let value = match found {
        Ok(t) => t.value,
        // No duration, however long, reaches the level: above its static threshold the force
        // still cannot carry the grain to the crest (seen on a poured bed's pocket whose pivot
        // axis is steeply tilted, where the force's moment vanishes before the crest). Like a
        // force below the threshold: no pulse entrains, the duration is +∞.
        Err(RunnerError::Pivot(entrain_pivot::PivotError::NoBracket {
            what: "duration",
            lo,
            ..
        })) if lo >= pivot.free_fall_time() => return Ok(None),
        Err(e) => return Err(e),
    };
    let t_norm = units.t_norm(value);
    Ok(Some((t_norm, impulse_norm(shape, f, t_norm))))
}

/// A pocket studied, or why not (with the first message).
type Studied = Result<PocketRow, (Reason, String)>;

/// Every pocket of one bed (already built) for a grain of `diameter` (m).
pub fn evaluate(
    bed: &Bed,
    seed: u32,
    (sorting, ratio): (usize, usize),
    diameter: f64,
    setup: &Setup<'_>,
) -> Result<(BedResult, Vec<Pocket>), RunnerError> {
    let (pockets, census) = bed.pocket_census(diameter, setup.region)?;
    let (surface_sigma_ln_d, surface_spheres) = surface_sorting(bed, &pockets);
    let mut units = Vec::with_capacity(pockets.len() * setup.flows.len());
    for f in 0..setup.flows.len() {
        for p in 0..pockets.len() {
            units.push((f, p));
        }
    }
    let outcomes: Vec<Result<Studied, RunnerError>> = units
        .par_iter()
        .map(|&(f, p)| {
            let spec = placement_spec(diameter, setup.flows[f]);
            let (placement, pivot) = match model(bed, &pockets, p, &spec, setup, false) {
                Ok(m) => m,
                Err(r) => return Ok(Err(r)),
            };
            let mut critical_pulses = Vec::with_capacity(setup.levels.len() * setup.f_over_w.len());
            for level in setup.levels {
                for &fw in setup.f_over_w {
                    critical_pulses.push(critical(&pivot, setup.shape, level, fw)?);
                }
            }
            let pocket = &pockets[p];
            Ok(Ok(PocketRow {
                seed,
                sorting,
                ratio,
                flow: f,
                pocket: p,
                supports: pocket.supports,
                rest: pocket.rest.to_array(),
                downstream: match placement.downstream {
                    Downstream::Edge { .. } => "edge",
                    Downstream::Vertex { .. } => "vertex",
                },
                pivot_pair: match pivot.pivoting {
                    Pivoting::Pair(i, j) => vec![pocket.supports[i], pocket.supports[j]],
                    Pivoting::Single(k) => vec![pocket.supports[k]],
                },
                theta0: pivot.theta0,
                r_over_d: pivot.path_radius / pivot.diameter,
                m_mod_over_m: pivot.modified_mass / pivot.mass,
                static_f_over_w: pivot.static_threshold(),
                critical: critical_pulses,
            }))
        })
        .collect();
    let mut result = BedResult {
        census,
        pockets: pockets.len(),
        surface_sigma_ln_d,
        surface_spheres,
        ..BedResult::default()
    };
    for o in outcomes {
        match o? {
            Ok(row) => result.rows.push(row),
            Err((reason, message)) => {
                match result.rejected.iter_mut().find(|(r, _, _)| *r == reason) {
                    Some(entry) => entry.1 += 1,
                    None => result.rejected.push((reason, 1, message)),
                }
            }
        }
    }
    result.rejected.sort_by_key(|(r, _, _)| *r);
    Ok((result, pockets))
}

/// Summary statistics of a sample: its size, mean, standard deviation and quantiles, with the
/// values that are +∞ (a force below a pocket's static threshold: no pulse entrains) counted
/// and ranked above every finite value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Values, infinite ones included.
    pub n: usize,
    /// Values that are +∞.
    pub infinite: usize,
    /// Mean of the finite values (NaN when none).
    pub mean: f64,
    /// Standard deviation of the finite values (n − 1; NaN when fewer than two).
    pub std: f64,
    /// Quantiles at [`QUANTILES`], over all values (+∞ where the quantile falls among the
    /// infinite ones).
    pub q: [f64; 5],
}

/// The quantiles reported: 10, 25, 50, 75 and 90 %.
pub const QUANTILES: [f64; 5] = [0.1, 0.25, 0.5, 0.75, 0.9];

impl Stats {
    /// The statistics of `values` (+∞ allowed; NaN values are not expected and are dropped).
    pub fn of(values: &[f64]) -> Stats {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
        v.sort_by(f64::total_cmp);
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let nf = finite.len() as f64;
        let mean = if finite.is_empty() {
            f64::NAN
        } else {
            finite.iter().sum::<f64>() / nf
        };
        let std = if finite.len() < 2 {
            f64::NAN
        } else {
            (finite.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt()
        };
        Stats {
            n: v.len(),
            infinite: v.len() - finite.len(),
            mean,
            std,
            q: QUANTILES.map(|p| quantile(&v, p)),
        }
    }
}

/// The `p` quantile of sorted `v` by linear interpolation between order statistics (Hyndman &
/// Fan's type 7, the default of R and NumPy); NaN for an empty sample.
pub fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = p * (v.len() - 1) as f64;
    let (i, frac) = (h.floor() as usize, h - h.floor());
    let j = (i + 1).min(v.len() - 1);
    if frac == 0.0 || v[i] == v[j] {
        v[i]
    } else {
        v[i] + frac * (v[j] - v[i])
    }
}
