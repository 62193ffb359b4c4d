//! Mobile–mobile contacts: a Verlet pair list over a dynamic uniform grid, rebuilt only after
//! some body has drifted half the skin since the last build, with each pair's contact history
//! carried over from one build to the next; the pair-force kernel, and the pass that adds each
//! pair to its two bodies in pair order whatever the thread count.

use entrain_base::Grid;
use entrain_contact::{ContactLaw, ContactOutput, Kinematics};
use glam::DVec3;

use crate::DemError;
use crate::bodies::{Kin, Load};
use crate::parallel;
use crate::record::{ContactEvent, Partner};

/// The candidate pairs (i < j, sorted), their contact history (`Some` while touching) and the
/// positions they were listed at.
#[derive(Debug, Clone)]
pub(crate) struct PairList<S> {
    pub pairs: Vec<[u32; 2]>,
    pub state: Vec<Option<S>>,
    /// Per pair, r_i + r_j (radii never change once a body is in): the first test of a pair
    /// reads one number in list order instead of two radii by index.
    reach: Vec<f64>,
    listed_at: Vec<DVec3>,
    // Scratch kept between builds so a rebuild does not allocate once warm.
    grid: Grid,
    fresh: Vec<[u32; 2]>,
    fresh_state: Vec<Option<S>>,
    /// Pairs that were touching and left the list at the last rebuild (only with a skin so thin
    /// that a pair can move from contact to beyond reach in one step): their closings.
    pub dropped_open: Vec<[u32; 2]>,
    pub rebuilds: u64,
}

impl<S: Copy> Default for PairList<S> {
    fn default() -> Self {
        Self {
            pairs: vec![],
            state: vec![],
            reach: vec![],
            listed_at: vec![],
            grid: Grid::default(),
            fresh: vec![],
            fresh_state: vec![],
            dropped_open: vec![],
            rebuilds: 0,
        }
    }
}

impl<S: Copy> PairList<S> {
    /// Marks the list for a rebuild at the next check (its reach has changed).
    pub fn invalidate(&mut self) {
        self.listed_at.clear();
    }

    /// The positions the list was made at (empty once marked for a rebuild).
    pub fn listed_at(&self) -> &[DVec3] {
        &self.listed_at
    }

    /// Whether any body has moved more than `half_skin` since the list was built (or bodies
    /// were added).
    pub fn stale(&self, position: &[DVec3], half_skin: f64) -> bool {
        if self.listed_at.len() != position.len() {
            return true;
        }
        let limit = half_skin * half_skin;
        // In pieces on rayon: on the calling thread this test was ~3 % of the settling scene's
        // two-thread step (callgrind, the instructions outside the pieces).
        let moved = |(p, q): (&[DVec3], &[DVec3])| {
            if p.iter()
                .zip(q)
                .any(|(p, q)| (*p - *q).length_squared() > limit)
            {
                Err(())
            } else {
                Ok(())
            }
        };
        parallel::try_for_pieces(
            position.len(),
            1024,
            (position, &self.listed_at[..]),
            |_, l| moved(l),
        )
        .is_err()
    }

    /// Rebuilds the list: every pair closer than r_i + r_j + skin.
    pub fn rebuild(&mut self, position: &[DVec3], radius: &[f64], skin: f64) {
        self.rebuilds += 1;
        let n = position.len();
        self.listed_at.clear();
        self.listed_at.extend_from_slice(position);
        self.fresh.clear();
        if n >= 2 {
            // Cells of 2 r_max + skin (the grid coarsens them when the bodies are spread far
            // apart); a body's partners lie within one such edge of it.
            let r_max = radius.iter().fold(0.0_f64, |m, &r| m.max(r));
            let edge = 2.0 * r_max + skin;
            self.grid.rebuild(n, |i| position[i], edge);
            self.scan(edge, position, radius, skin);
            self.fresh.sort_unstable();
        }
        self.carry_histories();
        self.reach.clear();
        self.reach.extend(
            self.pairs
                .iter()
                .map(|p| radius[p[0] as usize] + radius[p[1] as usize]),
        );
    }

    /// Every pair within reach, from the cells within one edge of each body, into `fresh`.
    fn scan(&mut self, edge: f64, position: &[DVec3], radius: &[f64], skin: f64) {
        let (grid, fresh) = (&self.grid, &mut self.fresh);
        for (i, &p) in position.iter().enumerate() {
            grid.query(p, edge, |j| {
                if j > i {
                    let reach = radius[i] + radius[j] + skin;
                    if (position[j] - p).length_squared() < reach * reach {
                        fresh.push([i as u32, j as u32]);
                    }
                }
            });
        }
    }

    /// Carries the history of pairs listed before and after (both lists are sorted), notes the
    /// open pairs that are not listed any more, and makes the fresh list the list.
    fn carry_histories(&mut self) {
        self.fresh_state.clear();
        self.dropped_open.clear();
        let mut old = 0;
        for p in &self.fresh {
            while old < self.pairs.len() && self.pairs[old] < *p {
                if self.state[old].is_some() {
                    self.dropped_open.push(self.pairs[old]);
                }
                old += 1;
            }
            let carried = if old < self.pairs.len() && self.pairs[old] == *p {
                old += 1;
                self.state[old - 1]
            } else {
                None
            };
            self.fresh_state.push(carried);
        }
        for k in old..self.pairs.len() {
            if self.state[k].is_some() {
                self.dropped_open.push(self.pairs[k]);
            }
        }
        std::mem::swap(&mut self.pairs, &mut self.fresh);
        std::mem::swap(&mut self.state, &mut self.fresh_state);
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.state.capacity() * std::mem::size_of::<Option<S>>()
            + self.reach.capacity() * 8
            + self.listed_at.capacity() * 24
            + self.grid.heap_bytes()
            + self.fresh.capacity() * 8
            + self.fresh_state.capacity() * std::mem::size_of::<Option<S>>()
    }
}

/// What one mobile pair keeps of its last evaluation: its force on the first body (for
/// [`PairContacts::force_between`]) and whether it was and is touching (for the events).
#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    force: DVec3,
    was: bool,
    touching: bool,
}

/// What a touching pair hands its two bodies besides the force, kept per pair only on rayon,
/// where the pairs are added to the loads after they are all evaluated (on the calling thread
/// each goes straight into the loads).
#[derive(Debug, Clone, Copy, Default)]
struct PairShare {
    torque1: DVec3,
    torque2: DVec3,
    /// (|F_t| / (μ |F_n|))², while the friction is watched.
    friction: f64,
}

/// The energy account's part of a [`PairShare`], kept only while the account is.
#[derive(Debug, Clone, Copy, Default)]
struct PairDashpots {
    viscous_force: DVec3,
    viscous_torque1: DVec3,
    viscous_torque2: DVec3,
    slip: f64,
}

/// A lane that may be empty while the others are not (the dashpots' without an energy
/// account): it splits where it has items, and stays empty where it has none.
struct Padded<'a, T>(&'a mut [T]);

impl<T: Send> parallel::Split for Padded<'_, T> {
    fn split(self, at: usize) -> (Self, Self) {
        if self.0.is_empty() {
            (Padded(&mut []), Padded(&mut []))
        } else {
            let (a, b) = self.0.split_at_mut(at);
            (Padded(a), Padded(b))
        }
    }
}

/// Why a pair failed: its law refused it, or it overlapped too deep (the first body named).
enum PairFailure {
    Contact(entrain_contact::ContactError),
    Overlap(usize),
}

impl From<entrain_contact::ContactError> for PairFailure {
    fn from(e: entrain_contact::ContactError) -> Self {
        PairFailure::Contact(e)
    }
}

/// The mobile pairs: their list and what each gave at the last evaluation.
#[derive(Debug, Clone)]
pub(crate) struct PairContacts<S> {
    pub list: PairList<S>,
    out: Vec<PairOut>,
    /// Per pair, what the rayon path adds to the loads after the pairs are evaluated (empty
    /// while every evaluation runs on the calling thread; `dashpots` also while no energy
    /// account is kept).
    shares: Vec<PairShare>,
    dashpots: Vec<PairDashpots>,
    /// How the rayon path splits the additions into the loads over the threads.
    plan: AddPlan,
}

impl<S: Copy> Default for PairContacts<S> {
    fn default() -> Self {
        Self {
            list: PairList::default(),
            out: vec![],
            shares: vec![],
            dashpots: vec![],
            plan: AddPlan::default(),
        }
    }
}

/// The additions of the pairs into the loads, split over the threads so that each body still
/// receives its pairs' parts in pair order, as the one-thread pass adds them (bit for bit). The
/// pairs are sorted by their first body (and then the second), so each share of bodies has a
/// block of the pairs whose first body is its; its bodies' parts as second bodies of earlier
/// pairs all come before that block, and are listed. Each share then adds, in order, those
/// listed parts and its block's, and leaves a block pair's second part to the later share that
/// lists it. On the calling thread this pass was ~2 % of the settling scene's two-thread step
/// (callgrind, the instructions outside the pieces).
#[derive(Debug, Clone, Default)]
struct AddPlan {
    /// What the plan was made for: the list's rebuild count, the bodies, the shares.
    made_for: (u64, usize, usize),
    /// Share t has the bodies `body[t]..body[t + 1]` and the pairs `pair[t]..pair[t + 1]`.
    body: Vec<usize>,
    pair: Vec<usize>,
    /// Per share, the pairs before its block whose second body is its, in pair order.
    incoming: Vec<Vec<u32>>,
}

impl AddPlan {
    /// The plan for `pairs` (sorted) over `n` bodies in `shares` shares: blocks of about equal
    /// numbers of pairs, cut where the first body changes.
    fn make(&mut self, made_for: (u64, usize, usize), pairs: &[[u32; 2]], n: usize, shares: usize) {
        let m = pairs.len();
        self.made_for = made_for;
        self.body.clear();
        self.pair.clear();
        self.body.push(0);
        self.pair.push(0);
        for t in 1..shares {
            let k = (t * m / shares).max(*self.pair.last().unwrap_or(&0));
            let first = pairs.get(k).map_or(n, |p| p[0] as usize);
            let first = first.max(*self.body.last().unwrap_or(&0));
            self.body.push(first);
            self.pair
                .push(pairs.partition_point(|p| (p[0] as usize) < first));
        }
        self.body.push(n);
        self.pair.push(m);
        self.incoming.resize_with(shares, Vec::new);
        for list in &mut self.incoming {
            list.clear();
        }
        let share_of = |b: usize| self.body[1..].partition_point(|&start| start <= b);
        for (k, p) in pairs.iter().enumerate() {
            let (a, b) = (share_of(p[0] as usize), share_of(p[1] as usize));
            if b != a {
                self.incoming[b].push(k as u32);
            }
        }
    }
}

/// Calls `f(t, loads of share t)` for the shares `from..to` of `plan`, side by side on rayon;
/// `load` holds the bodies of those shares.
fn for_shares(
    from: usize,
    to: usize,
    plan: &AddPlan,
    load: &mut [Load],
    f: &(impl Fn(usize, &mut [Load]) + Sync),
) {
    if to - from == 1 {
        return f(from, load);
    }
    let mid = (from + to) / 2;
    let (low, high) = load.split_at_mut(plan.body[mid] - plan.body[from]);
    rayon::join(
        || for_shares(from, mid, plan, low, f),
        || for_shares(mid, to, plan, high, f),
    );
}

impl PairFailure {
    /// The engine's error for it, at `time` with step `dt`.
    fn error(self, time: f64, dt: f64) -> DemError {
        match self {
            PairFailure::Contact(e) => DemError::Contact(e),
            PairFailure::Overlap(body) => DemError::Unstable {
                body,
                time,
                what: "overlap beyond 10 % of a radius (with another mobile body)",
                dt,
            },
        }
    }
}

/// What every pair of one evaluation reads.
struct PairScene<'a, 'k, L> {
    law: &'a L,
    kin: &'a Kin<'k>,
    advance: f64,
    /// 1/μ² of the law's Coulomb limit, for the friction ratio (0 for a frictionless law).
    inv_mu2: f64,
}

impl<S: Copy + Default + Send + Sync> PairContacts<S> {
    /// Heap bytes held by the list, its scratch and the per-pair outputs.
    pub fn heap_bytes(&self) -> usize {
        self.list.heap_bytes()
            + self.out.capacity() * std::mem::size_of::<PairOut>()
            + self.shares.capacity() * std::mem::size_of::<PairShare>()
            + self.dashpots.capacity() * std::mem::size_of::<PairDashpots>()
    }

    /// The force on body `i` from mobile body `j` at the last evaluation (N): zero when the
    /// pair is not listed or was not touching then. Each pair keeps the force on its first
    /// body, so the second body's is its negative.
    pub fn force_between(&self, i: usize, j: usize) -> DVec3 {
        let (key, sign) = if i < j {
            ([i as u32, j as u32], 1.0)
        } else {
            ([j as u32, i as u32], -1.0)
        };
        match self.list.pairs.binary_search(&key) {
            Ok(k) => match self.out.get(k) {
                Some(out) if out.touching && i != j => sign * out.force,
                _ => DVec3::ZERO,
            },
            Err(_) => DVec3::ZERO,
        }
    }

    /// Every pair touching now, as (i, j, kinematics, history), in pair order; only those with
    /// body `only` when given.
    pub fn for_each_open(
        &self,
        kin: &Kin<'_>,
        only: Option<usize>,
        mut visit: impl FnMut(usize, usize, &Kinematics, &S),
    ) {
        for (p, s) in self.list.pairs.iter().zip(&self.list.state) {
            let (i, j) = (p[0] as usize, p[1] as usize);
            if only.is_some_and(|b| b != i && b != j) {
                continue;
            }
            if let Ok(Some(k)) = Kinematics::sphere_sphere(&kin.body(i), &kin.body(j)) {
                visit(i, j, &k, &s.unwrap_or_default());
            }
        }
    }

    /// Evaluates every pair and adds what each gives to its two bodies' loads; the histories
    /// advance by `advance` (s). With `track`, the dashpots' parts and the slip are added too
    /// (the energy account's); with `friction`, each pair's friction ratio is noted. With
    /// `events`, the pairs opened and closed are appended to it.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn evaluate<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        kin: &Kin<'_>,
        load: &mut [Load],
        (time, dt, advance): (f64, f64, f64),
        skin: (f64, Option<bool>),
        (track, friction): (bool, bool),
        events: Option<&mut Vec<ContactEvent>>,
    ) -> Result<(), DemError> {
        let scene = self.refresh(law, kin, advance, skin);
        // A copy of the loops for each pair of switches, as for the bed: the account's and the
        // ratio's work are compiled only into the copies that keep them.
        match (track, friction) {
            (false, false) => self.each_pair::<L, false, false>(&scene, load),
            (true, false) => self.each_pair::<L, true, false>(&scene, load),
            (false, true) => self.each_pair::<L, false, true>(&scene, load),
            (true, true) => self.each_pair::<L, true, true>(&scene, load),
        }
        .map_err(|f| f.error(time, dt))?;
        if let Some(log) = events {
            self.note_events(time, log);
        }
        Ok(())
    }

    /// The first half of [`PairContacts::evaluate`] on rayon, which needs no load: the list
    /// refreshed and every pair evaluated in pieces, its parts kept per pair. It can run beside
    /// the bed's contacts (`Contacts::evaluate`): one fork and join a step fewer.
    #[inline(always)]
    pub fn evaluate_apart<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        kin: &Kin<'_>,
        (time, dt, advance): (f64, f64, f64),
        skin: (f64, Option<bool>),
        (track, friction): (bool, bool),
    ) -> Result<(), DemError> {
        let scene = self.refresh(law, kin, advance, skin);
        match (track, friction) {
            (false, false) => self.pieces::<L, false, false>(&scene),
            (true, false) => self.pieces::<L, true, false>(&scene),
            (false, true) => self.pieces::<L, false, true>(&scene),
            (true, true) => self.pieces::<L, true, true>(&scene),
        }
        .map_err(|f| f.error(time, dt))
    }

    /// The second half: what [`PairContacts::evaluate_apart`] kept, into the loads, and the
    /// events.
    pub fn add_apart(
        &mut self,
        load: &mut [Load],
        time: f64,
        (track, friction): (bool, bool),
        events: Option<&mut Vec<ContactEvent>>,
    ) {
        match (track, friction) {
            (false, false) => self.add::<false, false>(load),
            (true, false) => self.add::<true, false>(load),
            (false, true) => self.add::<false, true>(load),
            (true, true) => self.add::<true, true>(load),
        }
        if let Some(log) = events {
            self.note_events(time, log);
        }
    }

    /// The list rebuilt if any body has moved half the skin (`skin.1`: whether one has, when
    /// the drift has tested it already), a record per pair, and what the pairs of this
    /// evaluation read.
    #[inline(always)]
    fn refresh<'a, 'k, L: ContactLaw<State = S>>(
        &mut self,
        law: &'a L,
        kin: &'a Kin<'k>,
        advance: f64,
        (skin, moved): (f64, Option<bool>),
    ) -> PairScene<'a, 'k, L> {
        let list = &mut self.list;
        let stale = match moved {
            // The drift made the test already (`Integrator::kick_drift`).
            Some(moved) => moved || list.listed_at.len() != kin.position().len(),
            None => list.stale(kin.position(), 0.5 * skin),
        };
        if stale {
            list.rebuild(kin.position(), kin.radius(), skin);
        } else {
            list.dropped_open.clear();
        }
        self.out.resize(list.pairs.len(), PairOut::default());
        PairScene {
            law,
            kin,
            advance,
            inv_mu2: law.friction().map_or(0.0, |mu| 1.0 / (mu * mu)),
        }
    }

    /// Every pair into its bodies' loads. Each body's pairs are summed in pair order whichever
    /// path runs, so the loads are the same bit for bit on any thread count: on the calling
    /// thread one pass adds each pair to both its bodies as it goes; on rayon the pairs are
    /// evaluated in pieces, and then added in the same order and with the same arithmetic.
    #[inline(always)]
    fn each_pair<L: ContactLaw<State = S>, const TRACK: bool, const FRICTION: bool>(
        &mut self,
        scene: &PairScene<'_, '_, L>,
        load: &mut [Load],
    ) -> Result<(), PairFailure> {
        let list = &mut self.list;
        let m = list.pairs.len();
        if !parallel::parallel(m.max(load.len())) {
            // One pass, no per-pair record of torques and dashpots to write and read back. With
            // the early test of `pair`, it took the settling scene's first ten steps from 849
            // to 771 instructions a particle-step (`examples/settle_steps.rs` under callgrind,
            // one thread; `docs/performance.md` has the times).
            let lanes = list.pairs.iter().zip(&list.reach);
            for (((p, &reach), s), o) in lanes.zip(&mut list.state).zip(&mut self.out) {
                let Some(c) = pair(scene, p, reach, s, o)? else {
                    continue;
                };
                // Written out rather than through `Load::add`: through the method (the same
                // additions) the dense pile took 1,144 instructions a particle-step, not 1,069.
                let (i, j) = (p[0] as usize, p[1] as usize);
                let first = &mut load[i];
                if FRICTION {
                    first.note_friction(&c, scene.inv_mu2);
                }
                first.force += c.force;
                first.torque += c.torque1;
                if TRACK {
                    first.viscous_force += c.viscous_force;
                    first.viscous_torque += c.viscous_torque1;
                    first.slip += c.dissipation.slip();
                }
                let second = &mut load[j];
                if FRICTION {
                    second.note_friction(&c, scene.inv_mu2);
                }
                second.force -= c.force;
                second.torque += c.torque2;
                if TRACK {
                    second.viscous_force -= c.viscous_force;
                    second.viscous_torque += c.viscous_torque2;
                }
            }
            return Ok(());
        }
        self.pieces::<L, TRACK, FRICTION>(scene)?;
        self.add::<TRACK, FRICTION>(load);
        Ok(())
    }

    /// Every pair evaluated in pieces on rayon, its parts kept per pair for
    /// [`PairContacts::add`].
    #[inline(always)]
    fn pieces<L: ContactLaw<State = S>, const TRACK: bool, const FRICTION: bool>(
        &mut self,
        scene: &PairScene<'_, '_, L>,
    ) -> Result<(), PairFailure> {
        let list = &mut self.list;
        let m = list.pairs.len();
        self.shares.resize(m, PairShare::default());
        if TRACK {
            self.dashpots.resize(m, PairDashpots::default());
        }
        // Without the account the dashpots' lane is empty, and so is every piece of it.
        let dashpots = if TRACK {
            &mut self.dashpots[..]
        } else {
            &mut [][..]
        };
        let lanes = (
            (&list.pairs[..], &list.reach[..]),
            &mut list.state[..],
            &mut self.out[..],
            &mut self.shares[..],
            Padded(dashpots),
        );
        parallel::try_for_pieces(
            m,
            256,
            lanes,
            |_, ((pairs, reach), state, out, shares, dashpots)| {
                let lanes = pairs
                    .iter()
                    .zip(reach)
                    .zip(state.iter_mut())
                    .zip(out.iter_mut());
                for (k, (((p, &reach), s), o)) in lanes.enumerate() {
                    let Some(c) = pair(scene, p, reach, s, o)? else {
                        continue;
                    };
                    let mut ratio = Load::default();
                    if FRICTION {
                        ratio.note_friction(&c, scene.inv_mu2);
                    }
                    shares[k] = PairShare {
                        torque1: c.torque1,
                        torque2: c.torque2,
                        friction: ratio.friction,
                    };
                    if TRACK {
                        dashpots.0[k] = PairDashpots {
                            viscous_force: c.viscous_force,
                            viscous_torque1: c.viscous_torque1,
                            viscous_torque2: c.viscous_torque2,
                            slip: c.dissipation.slip(),
                        };
                    }
                }
                Ok::<(), PairFailure>(())
            },
        )
    }

    /// What [`PairContacts::pieces`] kept, into the loads: each body's parts in pair order, as
    /// the one-thread pass adds them.
    fn add<const TRACK: bool, const FRICTION: bool>(&mut self, load: &mut [Load]) {
        // Into the loads, each body's parts in pair order as the one-thread pass adds them: the
        // same sums bit for bit whatever the thread count ([`AddPlan`]). A per-body gather in
        // parallel instead read the pairs out of order, and two threads ran the dense pile at
        // 1.06× one in a run of `benches/peers/compare.sh`.
        let list = &self.list;
        let threads = rayon::current_num_threads();
        let made_for = (list.rebuilds, load.len(), threads);
        if self.plan.made_for != made_for || self.plan.body.len() != threads + 1 {
            self.plan.make(made_for, &list.pairs, load.len(), threads);
        }
        let (out, shares, dashpots, plan) = (&self.out, &self.shares, &self.dashpots, &self.plan);
        let pairs = &list.pairs[..];
        let first = |l: &mut Load, k: usize| {
            let (o, b) = (&out[k], &shares[k]);
            if FRICTION {
                l.friction = l.friction.max(b.friction);
            }
            l.force += o.force;
            l.torque += b.torque1;
            if TRACK {
                let d = &dashpots[k];
                l.viscous_force += d.viscous_force;
                l.viscous_torque += d.viscous_torque1;
                l.slip += d.slip;
            }
        };
        let second = |l: &mut Load, k: usize| {
            let (o, b) = (&out[k], &shares[k]);
            if FRICTION {
                l.friction = l.friction.max(b.friction);
            }
            l.force -= o.force;
            l.torque += b.torque2;
            if TRACK {
                let d = &dashpots[k];
                l.viscous_force -= d.viscous_force;
                l.viscous_torque += d.viscous_torque2;
            }
        };
        for_shares(0, threads, plan, load, &|t, load| {
            let (start, end) = (plan.body[t], plan.body[t + 1]);
            for &k in &plan.incoming[t] {
                let k = k as usize;
                if out[k].touching {
                    second(&mut load[pairs[k][1] as usize - start], k);
                }
            }
            // Zipped over the block: no bounds check on the pairs and their records.
            let block = plan.pair[t]..plan.pair[t + 1];
            let records = pairs[block.clone()].iter().zip(&out[block.clone()]);
            for (k, (p, o)) in block.zip(records) {
                if !o.touching {
                    continue;
                }
                let (i, j) = (p[0] as usize, p[1] as usize);
                first(&mut load[i - start], k);
                if j < end {
                    second(&mut load[j - start], k);
                }
            }
        });
    }

    /// The pairs opened and closed at the last evaluation, each reported on its first body.
    fn note_events(&self, time: f64, log: &mut Vec<ContactEvent>) {
        let event = |p: &[u32; 2], opened| ContactEvent {
            time,
            body: p[0] as usize,
            partner: Partner::Mobile(p[1]),
            opened,
        };
        for p in &self.list.dropped_open {
            log.push(event(p, false));
        }
        for (p, out) in self.list.pairs.iter().zip(&self.out) {
            if out.was != out.touching {
                log.push(event(p, out.touching));
            }
        }
    }
}

/// One mobile pair (`reach` = r_i + r_j): its contact, if any, with its history; `out` notes
/// whether it was and is touching and its force. The centres decide first, without a square
/// root: most candidates of a moving pack are not touching, and need nothing else read.
#[inline(always)]
fn pair<L: ContactLaw>(
    scene: &PairScene<'_, '_, L>,
    p: &[u32; 2],
    reach: f64,
    s: &mut Option<L::State>,
    out: &mut PairOut,
) -> Result<Option<ContactOutput>, PairFailure> {
    let (i, j) = (p[0] as usize, p[1] as usize);
    let kin = scene.kin;
    out.was = s.is_some();
    out.touching = false;
    // `Probe::touching` less its test for coincident centres (those go on to fail below); a
    // NaN compares false, so a broken state is no contact, as `Kinematics::sphere_sphere` has
    // it. Its test for two fixed bodies is left to the touching pairs: a body of infinite mass
    // is refused by the bed stage, which every evaluation runs first for every body.
    let near = (kin.position()[i] - kin.position()[j]).length_squared() < reach * reach;
    if !near {
        *s = None;
        return Ok(None);
    }
    let (a, b) = (kin.body(i), kin.body(j));
    let Some(k) = Kinematics::sphere_sphere(&a, &b)? else {
        *s = None;
        return Ok(None);
    };
    if k.overlap > 0.1 * a.radius.min(b.radius) {
        return Err(PairFailure::Overlap(i));
    }
    let state = s.get_or_insert_with(L::State::default);
    let c = scene.law.evaluate(&k, state, scene.advance);
    out.force = c.force;
    out.touching = true;
    Ok(Some(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plan gives every body its pairs' parts in pair order, each part once, as the
    /// one-thread pass does: random sorted pair lists (dense, sparse, crowded on a few bodies,
    /// empty) over 1 to 6 shares, walked as `each_pair` walks them.
    #[test]
    fn the_plan_keeps_each_bodys_pair_order() {
        let mut rng = entrain_base::random::SplitMix64(99);
        let mut next = || entrain_base::random::Stream::uniform(&mut rng);
        for case in 0..200 {
            let n = 1 + (next() * 300.0) as usize;
            let m = [0, 1, n / 3, 3 * n, 10 * n][case % 5];
            let crowd = case % 7 == 0;
            let mut pairs: Vec<[u32; 2]> = (0..m)
                .filter_map(|_| {
                    let i = if crowd {
                        (next() * 3.0) as usize
                    } else {
                        (next() * n as f64) as usize
                    };
                    let j = i + 1 + (next() * 20.0) as usize;
                    (j < n).then_some([i as u32, j as u32])
                })
                .collect();
            pairs.sort_unstable();
            pairs.dedup();
            // Each body's parts in the order the one-thread pass adds them.
            let mut serial = vec![vec![]; n];
            for (k, p) in pairs.iter().enumerate() {
                serial[p[0] as usize].push((k, 1));
                serial[p[1] as usize].push((k, 2));
            }
            for shares in 1..=6 {
                let mut plan = AddPlan::default();
                plan.make((0, n, shares), &pairs, n, shares);
                assert_eq!((plan.body[0], plan.body[shares]), (0, n));
                let mut got = vec![vec![]; n];
                for t in 0..shares {
                    let (start, end) = (plan.body[t], plan.body[t + 1]);
                    assert!(start <= end);
                    for &k in &plan.incoming[t] {
                        let j = pairs[k as usize][1] as usize;
                        assert!((start..end).contains(&j));
                        got[j].push((k as usize, 2));
                    }
                    let block = plan.pair[t]..plan.pair[t + 1];
                    for (k, p) in block.clone().zip(&pairs[block]) {
                        let (i, j) = (p[0] as usize, p[1] as usize);
                        assert!((start..end).contains(&i));
                        got[i].push((k, 1));
                        if j < end {
                            got[j].push((k, 2));
                        }
                    }
                }
                assert_eq!(got, serial, "case {case}, {shares} shares");
            }
        }
    }

    /// The grid finds exactly the pairs a brute-force search finds, and history survives a
    /// rebuild for pairs that stay listed.
    #[test]
    fn grid_pairs_match_brute_force_and_keep_history() {
        let mut rng = entrain_base::random::SplitMix64(12345);
        let mut next = || entrain_base::random::Stream::uniform(&mut rng);
        let n = 400;
        let pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(next(), next(), 0.3 * next()) * 0.1)
            .collect();
        let rad: Vec<f64> = (0..n).map(|_| 0.002 + 0.002 * next()).collect();
        let skin = 0.0005;
        let mut list = PairList::<u8>::default();
        list.rebuild(&pos, &rad, skin);
        let mut brute = vec![];
        for i in 0..n {
            for j in i + 1..n {
                if (pos[j] - pos[i]).length() < rad[i] + rad[j] + skin {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert_eq!(list.pairs, brute);
        assert!(!brute.is_empty());
        for (k, s) in list.state.iter_mut().enumerate() {
            *s = Some(k as u8);
        }
        let before: Vec<([u32; 2], Option<u8>)> = list
            .pairs
            .iter()
            .copied()
            .zip(list.state.iter().copied())
            .collect();
        list.rebuild(&pos, &rad, skin);
        let after: Vec<([u32; 2], Option<u8>)> = list
            .pairs
            .iter()
            .copied()
            .zip(list.state.iter().copied())
            .collect();
        assert_eq!(before, after);
    }
}
