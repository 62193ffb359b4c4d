//! The Distribution study: entrainment thresholds as distributions over the pockets of natural
//! (perturbed, randomised, poured) beds. Over seeds of a bed × bed sortings × grain/bed
//! diameter ratios × the pockets in a region × flow directions it gives, per pocket, the
//! rolling geometry (θ0, R, m_mod, the pivot pair), the static threshold and the exact model's
//! critical duration and impulse at each force F/W and level; pockets that cannot be studied
//! are counted by reason; summary statistics per sorting, ratio, level and force; optionally
//! the DEM on a seeded subsample of the pockets, searched from the exact prediction and
//! compared point by point. `docs/beds.md` ("Natural beds") has the definitions and the
//! outputs.

mod figures;
pub mod sample;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::time::Instant;

use entrain_bed::{Bed, BedSpec, Flow, Pocket, Region};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, lambda_ok, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::with_response;
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::response::{Exact, Given, Response};
use crate::results::{Id, Kind, Measured, Row};
use crate::scenario::Source;
use crate::search::threshold;
use crate::sink::{Sink, since};
use crate::units::{Units, impulse_norm};

pub use sample::{BedResult, PocketRow, Reason, Stats};

/// Range of the grain/bed diameter ratio: below ~0.155 a grain falls through a triangle of
/// touching equal spheres (2/√3 − 1); above 5 it rests on the crests of a few spheres of a bed
/// it dwarfs, and the pocket search examines ~ratio⁴ triples a sphere.
pub const RATIO_RANGE: (f64, f64) = (0.2, 5.0);
/// Range of a bed sorting σ (the standard deviation of ln d of the bed's random diameters):
/// 0 is a bed of nominal sizes; e = e^1 as geometric standard deviation is Folk's "poorly
/// sorted" (σ_φ = σ/ln 2 ≈ 1.44), beyond which a layer of spheres is no longer a model of a bed.
pub const SORTING_RANGE: (f64, f64) = (0.0, 1.0);
/// Most seeds of one study.
pub const MAX_SEEDS: u32 = 10_000;
/// Most pocket rows (pockets × flows × seeds × sortings × ratios) of one study, estimated from
/// the first bed: ~200 bytes each in memory and in the pockets file.
pub const MAX_POCKET_ROWS: f64 = 2e7;
/// Most DEM pockets of the subsample.
pub const MAX_DEM_POCKETS: usize = 10_000;

/// The Distribution study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributionSpec {
    /// Name (unique in the scenario; the stem of its files).
    pub name: String,
    /// The bed whose seeds are studied: `Inline((pieces: …))` or `Path("beds/….ron")`
    /// (relative to the scenario). Its placement, if any, is ignored.
    pub bed: Source<BedSpec>,
    /// Beds: seed k = 0, 1, … seeds − 1 adds k to every perturbation seed and every poured
    /// piece's seed of the bed (k = 0 is the bed as written). In [1, 10000]; more than 1 needs a
    /// perturbed or poured piece. Default 1.
    #[serde(default = "one")]
    pub seeds: u32,
    /// Only pockets whose grain rests (centre) inside this region (a bed `Region`, m); the
    /// candidate triples counted are those whose supports' centroid is inside. Default: all.
    #[serde(default)]
    pub region: Option<Region>,
    /// Flow directions, each studied on every pocket (the bed's `Flow`). Default
    /// `[PerpendicularToEdge(near_deg: 90.0)]`.
    #[serde(default = "default_flows")]
    pub flows: Vec<Flow>,
    /// Bed sortings σ, the standard deviation of ln d of the bed's random diameters, each in
    /// [0, 1]: a study axis (how the threshold distribution moves with the spread of bed sizes).
    /// For each σ, every piece with a perturbed diameter gets `LogNormal(sigma: σ)` about its
    /// nominal diameters, inside the bounds written for it (they keep a layer's spheres apart;
    /// the nominal diameter must lie inside them), and every poured piece gets a log-normal of
    /// the same median by number, truncated at e^{±3σ}; σ = 0 is the nominal sizes. Pieces
    /// without random diameters are left as they are. Default none: the bed as written, and no
    /// `sorting` in the rows' keys.
    #[serde(default)]
    pub sortings: Option<Vec<f64>>,
    /// Grain diameter over the bed's mean fixed-sphere diameter (of the bed as written, seed 0,
    /// whatever the sortings: the grain is the same on every sorting), each in [0.2, 5].
    /// Default `[1.0]`.
    #[serde(default = "default_ratios")]
    pub grain_ratios: Vec<f64>,
    /// Forces F/W (> 0, ≤ 1e6): for each, the shortest pulse reaching each level. A force not
    /// above a pocket's static threshold entrains no pulse: counted, ranked above every duration.
    pub f_over_w: Vec<f64>,
    /// Responses: `Lambda(λ)`, `Crest`, `Pockets(k, theory_lambda)` (the exact model's λ).
    /// Default `[Crest]`.
    #[serde(default = "default_levels")]
    pub levels: Vec<Level>,
    /// The DEM on a seeded subsample of the pockets (default none).
    #[serde(default)]
    pub dem: Option<DemSample>,
}

/// The DEM on a seeded subsample of the studied pockets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemSample {
    /// Pockets drawn (without replacement, from all pockets × flows × seeds × sortings × ratios
    /// studied), in [1, 10000]; all of them when there are fewer.
    pub pockets: usize,
    /// Seed of the draw. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Relative tolerance of the DEM's threshold search, in [1e-7, 0.1]. Default 1e-3.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

fn one() -> u32 {
    1
}
fn default_flows() -> Vec<Flow> {
    vec![Flow::PerpendicularToEdge { near_deg: 90.0 }]
}
fn default_ratios() -> Vec<f64> {
    vec![1.0]
}
fn default_levels() -> Vec<Level> {
    vec![Level::Crest]
}
fn default_tolerance() -> f64 {
    1e-3
}

/// The study's bed, resolved: its spec and the folder its relative paths are read from.
#[derive(Debug, Clone)]
pub struct Beds {
    /// The spec as written.
    pub spec: BedSpec,
    /// Where its relative paths (CSV pieces) are read from.
    pub base: PathBuf,
    /// The bed of seed 0 (as written), built.
    pub first: Bed,
    /// Its mean fixed-sphere diameter (m): the unit of the grain ratios.
    pub mean_diameter: f64,
}

impl DistributionSpec {
    /// Reads and builds the study's bed (seed 0); errors point at `bed`.
    pub fn beds(&self, ctx: &Context) -> Result<Beds, RunnerError> {
        let dir = ctx.file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let (spec, base) = match &self.bed {
            Source::Inline(s) => (s.clone(), dir),
            Source::Path(p) => {
                let file = dir.join(p);
                let spec = BedSpec::from_file(&file)
                    .map_err(|e| ctx.error("bed", format!("{}: {e}", file.display())))?;
                let base = file.parent().unwrap_or(Path::new(".")).to_path_buf();
                (spec, base)
            }
        };
        // Poured pieces are poured here (seed 0), and again for every other seed.
        let (first, _) = crate::poured::build(&sample::seeded(&spec, 0), &base)
            .map_err(|e| ctx.error("bed", e.to_string()))?;
        let radii = first.fixed.radii();
        if radii.is_empty() {
            return Err(ctx.error("bed", "the bed has no fixed spheres: no pockets to study"));
        }
        let mean_diameter = 2.0 * radii.iter().sum::<f64>() / radii.len() as f64;
        Ok(Beds {
            spec,
            base,
            first,
            mean_diameter,
        })
    }

    fn setup<'a>(&'a self, ctx: &Context) -> sample::Setup<'a> {
        sample::Setup {
            density: ctx.density,
            gravity: ctx.gravity,
            shape: ctx.pulse,
            flows: &self.flows,
            levels: &self.levels,
            f_over_w: &self.f_over_w,
            region: self.region.as_ref(),
        }
    }

    /// The sortings studied: `None` is the bed as written.
    pub fn sorting_levels(&self) -> Vec<Option<f64>> {
        match &self.sortings {
            None => vec![None],
            Some(v) => v.iter().copied().map(Some).collect(),
        }
    }

    /// The (sorting, ratio) classes in the study's order: sortings outer, ratios inner.
    pub fn classes(&self) -> Vec<(usize, usize)> {
        let ns = self.sorting_levels().len();
        (0..ns)
            .flat_map(|s| (0..self.grain_ratios.len()).map(move |r| (s, r)))
            .collect()
    }

    /// The label of a class in the figures: `d/d_bed = r`, preceded by `σ = s, ` with sortings.
    pub fn class_label(&self, s: usize, r: usize) -> String {
        match &self.sortings {
            None => format!("d/d_bed = {}", self.grain_ratios[r]),
            Some(v) => format!("σ = {}, d/d_bed = {}", v[s], self.grain_ratios[r]),
        }
    }

    /// The bed spec of seed `k` and sorting `s`.
    fn spec_of(&self, beds: &Beds, k: u32, s: usize) -> Result<BedSpec, String> {
        let seeded = sample::seeded(&beds.spec, k);
        match self.sorting_levels()[s] {
            None => Ok(seeded),
            Some(sigma) => sample::sorted(&seeded, sigma),
        }
    }

    /// The (seed, sorting) beds in the study's order: seeds outer, sortings inner.
    fn bed_units(&self) -> Vec<(u32, usize)> {
        let ns = self.sorting_levels().len();
        (0..self.seeds)
            .flat_map(|k| (0..ns).map(move |s| (k, s)))
            .collect()
    }

    /// Builds every bed (each seed and sorting once) and evaluates its pockets for every grain
    /// ratio, in parallel, in the study's order: seeds, then sortings, then ratios.
    pub fn evaluate(&self, ctx: &Context, beds: &Beds) -> Result<Evaluated, RunnerError> {
        let setup = self.setup(ctx);
        let units = self.bed_units();
        let sortings = self.sorting_levels();
        let done: Vec<Result<Vec<BedDone>, RunnerError>> = units
            .par_iter()
            .map(|&(k, s)| {
                let bed = if k == 0 && sortings[s].is_none() {
                    beds.first.clone()
                } else {
                    let at = |e: String| match sortings[s] {
                        None => ctx.error("seeds", format!("seed {k}: {e}")),
                        Some(x) => ctx.error("sortings", format!("seed {k}, sorting {x}: {e}")),
                    };
                    let spec = self.spec_of(beds, k, s).map_err(at)?;
                    crate::poured::build(&spec, &beds.base)
                        .map_err(|e| at(e.to_string()))?
                        .0
                };
                (0..self.grain_ratios.len())
                    .map(|r| {
                        let d = self.grain_ratios[r] * beds.mean_diameter;
                        let (result, pockets) = match sample::evaluate(&bed, k, (s, r), d, &setup) {
                            Ok(x) => x,
                            Err(RunnerError::Bed(e)) => {
                                let sorting =
                                    sortings[s].map_or(String::new(), |x| format!(", sorting {x}"));
                                return Err(ctx.error(
                                    "grain_ratios",
                                    format!(
                                        "seed {k}{sorting}, ratio {}: {e}",
                                        self.grain_ratios[r]
                                    ),
                                ));
                            }
                            Err(e) => return Err(e),
                        };
                        Ok((bed.clone(), result, pockets))
                    })
                    .collect()
            })
            .collect();
        let mut out = Evaluated {
            units: vec![],
            beds: vec![],
            results: vec![],
            mean_diameter: beds.mean_diameter,
            shape: ctx.pulse,
        };
        for (d, &(k, s)) in done.into_iter().zip(&units) {
            for (r, (bed, result, pockets)) in d?.into_iter().enumerate() {
                out.units.push((k, s, r));
                out.beds.push((bed, pockets));
                out.results.push(result);
            }
        }
        Ok(out)
    }
}

/// One bed built and evaluated: the bed, its result and its pockets (in the region).
type BedDone = (Bed, BedResult, Vec<Pocket>);

/// Every bed evaluated.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// The (seed, sorting, ratio) of each bed.
    pub units: Vec<(u32, usize, usize)>,
    /// The beds built and their pockets (in the region), in the same order.
    pub beds: Vec<(Bed, Vec<Pocket>)>,
    /// Their results.
    pub results: Vec<BedResult>,
    /// The unit of the grain ratios (m).
    pub mean_diameter: f64,
    /// The pulse shape the critical pulses are for.
    pub shape: entrain_pivot::Shape,
}

impl Evaluated {
    /// Every pocket row, beds in order.
    pub fn rows(&self) -> impl Iterator<Item = &PocketRow> {
        self.results.iter().flat_map(|r| r.rows.iter())
    }
}

/// One DEM point of the subsample.
#[derive(Debug, Clone, Copy)]
struct DemPoint {
    /// Index into `Evaluated::beds`.
    bed: usize,
    /// The pocket row.
    row: usize,
    level: usize,
    force: usize,
}

impl StudySpec for DistributionSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        self.dem.is_some()
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let axes = (self.classes().len() * self.levels.len() * self.f_over_w.len()) as f64;
        let mut plan = Plan {
            units: axes,
            files: 4.0 + 2.0 * figures::count(self) as f64,
            ..Plan::default()
        };
        if let Some(d) = &self.dem {
            let points = (d.pockets * self.levels.len() * self.f_over_w.len()) as f64;
            plan.units += points;
            // A search seeded with the exact prediction: a few trials, each the pulse (up to the
            // scenario pocket's t_ff, about) and the wait after it.
            let steps = ctx.trial_steps(ctx.units.t_ff);
            plan.dem_runs = points * crate::response::SEARCH_TRIALS;
            plan.dem_steps = plan.dem_runs * steps + d.pockets as f64 * ctx.settle_steps();
            plan.longest_run = steps;
        }
        plan
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            (1..=MAX_SEEDS).contains(&self.seeds),
            ctx,
            "seeds",
            "must be in [1, 10000] beds",
        )?;
        require(
            !self.flows.is_empty() && self.flows.len() <= 16,
            ctx,
            "flows",
            "give 1 to 16 flow directions",
        )?;
        for f in &self.flows {
            let deg = match *f {
                Flow::Angle { deg } => deg,
                Flow::PerpendicularToEdge { near_deg } | Flow::TowardsVertex { near_deg } => {
                    near_deg
                }
            };
            require(
                deg.is_finite() && deg.abs() <= 360.0,
                ctx,
                "flows",
                "each angle must be finite, in [-360, 360] degrees",
            )?;
        }
        let (lo, hi) = RATIO_RANGE;
        require(
            !self.grain_ratios.is_empty()
                && self.grain_ratios.len() <= 16
                && self
                    .grain_ratios
                    .iter()
                    .all(|r| r.is_finite() && (lo..=hi).contains(r)),
            ctx,
            "grain_ratios",
            &format!(
                "give 1 to 16 grain/bed diameter ratios, each in [{lo}, {hi}] (below ~0.155 a grain falls through a triangle of touching spheres)"
            ),
        )?;
        // A value given twice would give two rows one key: a resumed run would skip the second.
        let distinct = |v: &[f64]| v.iter().enumerate().all(|(i, x)| !v[..i].contains(x));
        require(
            distinct(&self.grain_ratios),
            ctx,
            "grain_ratios",
            "give each grain ratio once",
        )?;
        if let Some(v) = &self.sortings {
            require(distinct(v), ctx, "sortings", "give each sorting once")?;
            let (lo, hi) = SORTING_RANGE;
            require(
                !v.is_empty()
                    && v.len() <= 16
                    && v.iter().all(|x| x.is_finite() && (lo..=hi).contains(x)),
                ctx,
                "sortings",
                &format!(
                    "give 1 to 16 sortings σ (standard deviation of ln d of the bed's random diameters), each in [{lo}, {hi}]"
                ),
            )?;
        }
        require(
            !self.f_over_w.is_empty()
                && self.f_over_w.len() <= 64
                && self
                    .f_over_w
                    .iter()
                    .all(|f| f.is_finite() && *f > 0.0 && *f <= crate::limits::MAX_F_OVER_W),
            ctx,
            "f_over_w",
            "give 1 to 64 forces F/W, each in (0, 1e6]",
        )?;
        require(
            !self.levels.is_empty() && self.levels.len() <= 16,
            ctx,
            "levels",
            "give 1 to 16 levels",
        )?;
        for lv in &self.levels {
            let ok = match lv {
                Level::Lambda(x) => lambda_ok(*x),
                Level::Crest => true,
                Level::Pockets { k, theory_lambda } => {
                    (1..=1000).contains(k) && lambda_ok(*theory_lambda)
                }
            };
            require(
                ok,
                ctx,
                "levels",
                "λ must be in [1e-6, 1e3]; pockets k in [1, 1000] with theory_lambda in [1e-6, 1e3]",
            )?;
        }
        if let Some(r) = &self.region {
            r.validate("region")
                .map_err(|e| ctx.error("region", e.to_string()))?;
        }
        if let Some(d) = &self.dem {
            require(
                (1..=MAX_DEM_POCKETS).contains(&d.pockets),
                ctx,
                "dem.pockets",
                "must be in [1, 10000] pockets",
            )?;
            require(
                (1e-7..=0.1).contains(&d.tolerance),
                ctx,
                "dem.tolerance",
                "must be in [1e-7, 0.1]",
            )?;
            require(
                self.levels.iter().all(|l| {
                    matches!(l, Level::Crest) || matches!(l, Level::Lambda(x) if *x <= 1.0)
                }),
                ctx,
                "levels",
                "with `dem`, levels must be Lambda(λ ≤ 1) or Crest: the subsample's pockets are followed to their own crest only",
            )?;
        }
        let beds = self.beds(ctx)?;
        let random = |p: &entrain_bed::PieceSpec| {
            p.perturb.is_some() || matches!(p.kind, entrain_bed::PieceKind::Poured { .. })
        };
        if self.sortings.is_some() {
            // Every sorting's bed of seed 0 is built here when it is cheap (no pour), so that a
            // sorted layer the bed builder refuses (its nominal diameter outside the bounds of a
            // written `Uniform`) is refused before the run.
            let pours = beds
                .spec
                .pieces
                .iter()
                .any(|p| matches!(p.kind, entrain_bed::PieceKind::Poured { .. }));
            for (s, sigma) in self.sorting_levels().into_iter().enumerate() {
                let sigma = sigma.unwrap_or(0.0);
                let spec = self
                    .spec_of(&beds, 0, s)
                    .map_err(|e| ctx.error("sortings", format!("sorting {sigma}: {e}")))?;
                if pours {
                    // A pour is not made here, but its rewritten sizes are checked: a box must
                    // hold the largest grain, D50·e^{3σ}.
                    for (i, piece) in spec.pieces.iter().enumerate() {
                        if let Some(pour) = piece.kind.pour() {
                            pour.validate(&format!("pieces[{i}].kind.Poured"))
                                .map_err(|e| {
                                    ctx.error("sortings", format!("sorting {sigma}: {e}"))
                                })?;
                        }
                    }
                } else {
                    crate::poured::build(&spec, &beds.base).map_err(|e| {
                        ctx.error("sortings", format!("sorting {sigma}, seed 0: {e}"))
                    })?;
                }
            }
        }
        if self.seeds > 1 && !beds.spec.pieces.iter().any(random) {
            return Err(ctx.error(
                "seeds",
                format!(
                    "{} seeds of a bed with no perturbed or poured piece are {} identical beds: add `perturb: Some((seed: …, …))` to a piece, or use seeds: 1",
                    self.seeds, self.seeds
                ),
            ));
        }
        // The work: the first bed's pockets stand for every seed's.
        let first = self.grain_ratios[0] * beds.mean_diameter;
        let (pockets, _) = beds
            .first
            .pocket_census(first, self.region.as_ref())
            .map_err(|e| ctx.error("grain_ratios", e.to_string()))?;
        let rows = pockets.len() as f64
            * self.flows.len() as f64
            * f64::from(self.seeds)
            * self.classes().len() as f64;
        require(
            rows <= MAX_POCKET_ROWS,
            ctx,
            "seeds",
            &format!(
                "about {rows:.3e} pocket rows ({} pockets in the region × flows × seeds × sortings × ratios): at most {MAX_POCKET_ROWS:e}",
                pockets.len()
            ),
        )?;
        if pockets.is_empty() {
            return Err(ctx.error(
                "region",
                format!(
                    "no pocket of the bed (seed 0, ratio {}) rests in the region",
                    self.grain_ratios[0]
                ),
            ));
        }
        Ok(())
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let t0 = Instant::now();
        let beds = self.beds(ctx)?;
        let ev = self.evaluate(ctx, &beds)?;
        let exact_s = since(t0);
        let dir = sink.out().join("distribution");
        std::fs::create_dir_all(&dir).map_err(|source| RunnerError::Io {
            path: dir.clone(),
            source,
        })?;
        let files = files::write(&dir, self, &ev)?;
        sink.wrote(files);
        // The summary rows: one per sorting, ratio, level and force.
        let mut units = vec![];
        for (s, r) in self.classes() {
            for l in 0..self.levels.len() {
                for f in 0..self.f_over_w.len() {
                    units.push((s, r, l, f));
                }
            }
        }
        let mut rows = sink.units(
            &self.name,
            &units,
            |&u| self.summary_id(u),
            |_| 1.0,
            |&u| Ok(self.summary_measured(ctx, &ev, u, exact_s / units.len() as f64)),
        )?;
        if let Some(d) = &self.dem {
            rows.extend(self.dem_rows(ctx, sink, &ev, d)?);
        }
        if sink.plots() {
            let files = figures::write(sink.out(), self, ctx, &ev, &rows)?;
            sink.wrote(files);
        }
        Ok(Output {
            rows,
            energies: vec![],
        })
    }
}

impl DistributionSpec {
    /// `sorting=σ:` for the keys of a study with sortings, nothing without (the keys of a
    /// study written before sortings existed stay as they were).
    fn sorting_key(&self, s: usize) -> String {
        match &self.sortings {
            None => String::new(),
            Some(v) => format!("sorting={}:", v[s]),
        }
    }

    fn summary_id(&self, (s, r, l, f): (usize, usize, usize, usize)) -> Id {
        Id {
            study: self.name.clone(),
            kind: Kind::Distribution,
            engine: Engine::Pivot,
            target: Some(self.levels[l]),
            case: None,
            key: format!(
                "summary:{}ratio={}:{}:{}",
                self.sorting_key(s),
                self.grain_ratios[r],
                self.levels[l].label(),
                self.f_over_w[f]
            ),
        }
    }

    /// The critical durations (T/t_ff; +∞ below a pocket's static threshold) of sorting `s`,
    /// ratio `r`, level `l` and force `f`, over every pocket studied.
    pub fn durations(
        &self,
        ev: &Evaluated,
        (s, r): (usize, usize),
        l: usize,
        f: usize,
    ) -> Vec<f64> {
        let j = l * self.f_over_w.len() + f;
        ev.rows()
            .filter(|p| p.sorting == s && p.ratio == r)
            .map(|p| p.critical[j].map_or(f64::INFINITY, |c| c.0))
            .collect()
    }

    fn summary_measured(
        &self,
        ctx: &Context,
        ev: &Evaluated,
        (s, r, l, f): (usize, usize, usize, usize),
        wall_s: f64,
    ) -> Measured {
        let t = Stats::of(&self.durations(ev, (s, r), l, f));
        let fw = self.f_over_w[f];
        let finite = |x: f64| x.is_finite().then_some(x);
        Measured {
            f_over_w: Some(fw),
            t_norm: finite(t.q[2]),
            i_norm: finite(t.q[2]).map(|x| impulse_norm(ctx.pulse, fw, x)),
            converged: true,
            runs: t.n as u64,
            wall_s,
            note: format!(
                "{}grain ratio {}: {} pockets, {} below their static threshold; T/t_ff q10 {} q50 {} q90 {}, mean {} (finite), std {}",
                self.sortings
                    .as_ref()
                    .map_or(String::new(), |v| format!("sorting σ {}, ", v[s])),
                self.grain_ratios[r],
                t.n,
                t.infinite,
                fmt(t.q[0]),
                fmt(t.q[2]),
                fmt(t.q[4]),
                fmt(t.mean),
                fmt(t.std)
            ),
            ..Measured::default()
        }
    }

    /// The subsample: indices into the rows of all beds, drawn without replacement with the
    /// bed crate's generator (partial Fisher–Yates), then sorted.
    fn subsample(&self, ev: &Evaluated, d: &DemSample) -> Vec<(usize, usize)> {
        let all: Vec<(usize, usize)> = ev
            .results
            .iter()
            .enumerate()
            .flat_map(|(b, r)| (0..r.rows.len()).map(move |i| (b, i)))
            .collect();
        let n = d.pockets.min(all.len());
        let mut idx: Vec<usize> = (0..all.len()).collect();
        let mut rng = entrain_bed::rng::Rng::new(d.seed);
        for i in 0..n {
            let j = i + (rng.uniform() * (all.len() - i) as f64) as usize;
            idx.swap(i, j.min(all.len() - 1));
        }
        let mut picked: Vec<(usize, usize)> = idx[..n].iter().map(|&i| all[i]).collect();
        picked.sort_unstable();
        picked
    }

    fn dem_rows(
        &self,
        ctx: &Context,
        sink: &Sink,
        ev: &Evaluated,
        d: &DemSample,
    ) -> Result<Vec<Row>, RunnerError> {
        let mut points = vec![];
        for (bed, row) in self.subsample(ev, d) {
            for level in 0..self.levels.len() {
                for force in 0..self.f_over_w.len() {
                    let p = &ev.results[bed].rows[row];
                    if p.critical[level * self.f_over_w.len() + force].is_some() {
                        points.push(DemPoint {
                            bed,
                            row,
                            level,
                            force,
                        });
                    }
                }
            }
        }
        let setup = self.setup(ctx);
        // Every pocket's searches side by side in one pool's lanes (each trial in its own
        // pocket's scene), where the law has lanes.
        let pool = crate::lanes::LanePool::new();
        let lanes = crate::lanes::enabled() && crate::lanes::law_has_lanes(&ctx.law);
        let searches = || {
            sink.units(
                &self.name,
                &points,
                |p| self.dem_id(ev, p),
                |p| {
                    let row = &ev.results[p.bed].rows[p.row];
                    let t =
                        row.critical[p.level * self.f_over_w.len() + p.force].map_or(1.0, |c| c.0);
                    crate::response::SEARCH_TRIALS * ctx.trial_steps(t * ctx.units.t_ff)
                },
                |p| self.dem_point(ctx, &setup, ev, p, d, lanes.then_some(&pool)),
            )
        };
        if lanes {
            crate::lanes::side_by_side(&pool, points.len(), searches)
        } else {
            searches()
        }
    }

    fn dem_id(&self, ev: &Evaluated, p: &DemPoint) -> Id {
        let row = &ev.results[p.bed].rows[p.row];
        Id {
            study: self.name.clone(),
            kind: Kind::Distribution,
            engine: Engine::Dem,
            target: Some(self.levels[p.level]),
            case: None,
            key: format!(
                "dem:seed={}:{}ratio={}:flow={}:pocket={}:{}:{}",
                row.seed,
                self.sorting_key(row.sorting),
                self.grain_ratios[row.ratio],
                row.flow,
                row.pocket,
                self.levels[p.level].label(),
                self.f_over_w[p.force]
            ),
        }
    }

    /// One DEM threshold on a sampled pocket: the scene is the scenario's (law, control) with
    /// the seeded bed and the grain placed in that pocket (its chain followed, for the DEM's
    /// watch); the search starts from the exact model's duration. Its trials go to `pool`'s
    /// lanes when given and the scene has them.
    fn dem_point(
        &self,
        ctx: &Context,
        setup: &sample::Setup<'_>,
        ev: &Evaluated,
        p: &DemPoint,
        d: &DemSample,
        pool: Option<&crate::lanes::LanePool>,
    ) -> Result<Measured, RunnerError> {
        let t0 = Instant::now();
        let row = &ev.results[p.bed].rows[p.row];
        let (bed, pockets) = &ev.beds[p.bed];
        let diameter = self.grain_ratios[row.ratio] * ev.mean_diameter;
        let spec = sample::placement_spec(diameter, self.flows[row.flow]);
        let (placement, pivot) = sample::model(bed, pockets, row.pocket, &spec, setup, true)
            .map_err(|(_, m)| {
                RunnerError::Usage(format!("a sampled pocket cannot be placed again: {m}"))
            })?;
        let mut bed = bed.clone();
        bed.placement = Some(placement);
        let units = Units::of(&pivot);
        let pctx = Context {
            bed,
            pivot,
            units,
            ..ctx.clone()
        };
        let level = self.levels[p.level];
        let fw = self.f_over_w[p.force];
        let force = units.force(fw);
        let exact = Exact { pivot: &pivot };
        let guess = exact
            .solve(ctx.pulse, &level, Given::Force(force))
            .expect("the exact model has a solver")?;
        let t = with_response(&pctx, &ctx.law, &ctx.control, |scene| {
            let lanes = pool.and_then(|p| scene.in_lanes(p));
            let model: &dyn Response = match &lanes {
                Some(l) => l,
                None => scene,
            };
            threshold(
                model,
                ctx.pulse,
                &level,
                Given::Force(force),
                guess,
                d.tolerance,
            )
            .map(|t| (t, scene.dt()))
        })?;
        let (t, dt) = t;
        let t_norm = units.t_norm(t.value);
        Ok(Measured {
            f_over_w: Some(fw),
            t_s: Some(t.value),
            t_norm: Some(t_norm),
            i_norm: Some(impulse_norm(ctx.pulse, fw, t_norm)),
            converged: t.converged,
            runs: t.runs,
            dt_s: dt,
            error: Some(t.value / guess - 1.0),
            wall_s: since(t0),
            note: format!(
                "exact T/t_ff {}; θ0 {:.4}°",
                units.t_norm(guess),
                row.theta0.to_degrees()
            ),
            ..Measured::default()
        })
    }
}

fn fmt(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.is_infinite() {
        "inf".into()
    } else {
        format!("{x:.6e}")
    }
}

pub mod files;
