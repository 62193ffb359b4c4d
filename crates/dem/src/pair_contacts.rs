//! Mobile–mobile contacts: a Verlet pair list over a dynamic uniform grid, rebuilt only after
//! some body has drifted half the skin since the last build, with each pair's contact history
//! carried over from one build to the next; the pair-force kernel, and the per-body gather that
//! sums each body's pairs in one order whatever the thread count.

use entrain_base::Grid;
use entrain_contact::{ContactLaw, Kinematics};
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
    listed_at: Vec<DVec3>,
    // Scratch kept between builds so a rebuild does not allocate once warm.
    grid: Grid,
    fresh: Vec<[u32; 2]>,
    fresh_state: Vec<Option<S>>,
    /// Per body, the pairs it is in: `entries[offsets[i]..offsets[i + 1]]`, each a pair index
    /// times two plus its side (0: first body). In pair order, so a body's sum has one order.
    pub offsets: Vec<u32>,
    pub entries: Vec<u32>,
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
            listed_at: vec![],
            grid: Grid::default(),
            fresh: vec![],
            fresh_state: vec![],
            offsets: vec![],
            entries: vec![],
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

    /// Whether any body has moved more than `half_skin` since the list was built (or bodies
    /// were added).
    pub fn stale(&self, position: &[DVec3], half_skin: f64) -> bool {
        if self.listed_at.len() != position.len() {
            return true;
        }
        let limit = half_skin * half_skin;
        position
            .iter()
            .zip(&self.listed_at)
            .any(|(p, q)| (*p - *q).length_squared() > limit)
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
        self.index_bodies(n);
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

    /// Each body's pairs, for a gather that any thread count sums in the same order.
    fn index_bodies(&mut self, n: usize) {
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for p in &self.pairs {
            self.offsets[p[0] as usize + 1] += 1;
            self.offsets[p[1] as usize + 1] += 1;
        }
        for i in 1..=n {
            self.offsets[i] += self.offsets[i - 1];
        }
        self.entries.clear();
        self.entries.resize(2 * self.pairs.len(), 0);
        let mut fill: Vec<u32> = self.offsets[..n].to_vec();
        for (k, p) in self.pairs.iter().enumerate() {
            for (side, &b) in p.iter().enumerate() {
                let b = b as usize;
                self.entries[fill[b] as usize] = 2 * k as u32 + side as u32;
                fill[b] += 1;
            }
        }
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.state.capacity() * std::mem::size_of::<Option<S>>()
            + self.listed_at.capacity() * 24
            + self.grid.heap_bytes()
            + self.fresh.capacity() * 8
            + self.fresh_state.capacity() * std::mem::size_of::<Option<S>>()
            + 4 * (self.offsets.capacity() + self.entries.capacity())
    }
}

/// What one mobile pair gives its two bodies in one evaluation (kept compact: one per pair).
#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    force: DVec3,
    torque1: DVec3,
    torque2: DVec3,
    viscous_force: DVec3,
    viscous_torque1: DVec3,
    viscous_torque2: DVec3,
    slip: f64,
    /// (|F_t| / (μ |F_n|))², while the friction is watched.
    friction: f64,
    was: bool,
    touching: bool,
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
}

impl<S: Copy> Default for PairContacts<S> {
    fn default() -> Self {
        Self {
            list: PairList::default(),
            out: vec![],
        }
    }
}

impl<S: Copy + Default + Send + Sync> PairContacts<S> {
    /// Heap bytes held by the list, its scratch and the per-pair outputs.
    pub fn heap_bytes(&self) -> usize {
        self.list.heap_bytes() + self.out.capacity() * std::mem::size_of::<PairOut>()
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
    /// advance by `advance` (s). With `friction`, each pair's friction ratio is noted. With
    /// `events`, the pairs opened and closed are appended to it.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        kin: &Kin<'_>,
        load: &mut [Load],
        (time, dt, advance): (f64, f64, f64),
        skin: f64,
        friction: bool,
        events: Option<&mut Vec<ContactEvent>>,
    ) -> Result<(), DemError> {
        // 1/μ² when the friction ratio is watched (0 for a frictionless law), else none.
        let inv_mu2 = friction.then(|| law.friction().map_or(0.0, |mu| 1.0 / (mu * mu)));
        let list = &mut self.list;
        if list.stale(kin.position(), 0.5 * skin) {
            list.rebuild(kin.position(), kin.radius(), skin);
        } else {
            list.dropped_open.clear();
        }
        let m = list.pairs.len();
        self.out.resize(m, PairOut::default());
        let lanes = (&list.pairs, &mut list.state, &mut self.out);
        parallel::try_for_each(m, 256, lanes, |_, (p, s, out)| {
            pair(law, kin, advance, inv_mu2, p, s, out)
        })
        .map_err(|f| match f {
            PairFailure::Contact(e) => DemError::Contact(e),
            PairFailure::Overlap(body) => DemError::Unstable {
                body,
                time,
                what: "overlap beyond 10 % of a radius (with another mobile body)",
                dt,
            },
        })?;
        // Each body gathers its pairs in pair order: the same sums whatever the thread count.
        let (out, offsets, entries) = (&self.out, &list.offsets, &list.entries);
        parallel::for_each(load.len(), 256, load, |i, l| {
            for &e in &entries[offsets[i] as usize..offsets[i + 1] as usize] {
                let b = &out[(e >> 1) as usize];
                if !b.touching {
                    continue;
                }
                l.friction = l.friction.max(b.friction);
                if e & 1 == 0 {
                    l.force += b.force;
                    l.torque += b.torque1;
                    l.viscous_force += b.viscous_force;
                    l.viscous_torque += b.viscous_torque1;
                    l.slip += b.slip;
                } else {
                    l.force -= b.force;
                    l.torque += b.torque2;
                    l.viscous_force -= b.viscous_force;
                    l.viscous_torque += b.viscous_torque2;
                }
            }
        });
        if let Some(log) = events {
            self.note_events(time, log);
        }
        Ok(())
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

/// One mobile pair: its contact, if any, with its history.
#[inline(always)]
fn pair<L: ContactLaw>(
    law: &L,
    kin: &Kin<'_>,
    advance: f64,
    inv_mu2: Option<f64>,
    p: &[u32; 2],
    s: &mut Option<L::State>,
    out: &mut PairOut,
) -> Result<(), PairFailure> {
    let a = kin.body(p[0] as usize);
    let b = kin.body(p[1] as usize);
    out.was = s.is_some();
    out.touching = false;
    let k = Kinematics::sphere_sphere(&a, &b)?;
    let Some(k) = k else {
        *s = None;
        return Ok(());
    };
    if k.overlap > 0.1 * a.radius.min(b.radius) {
        return Err(PairFailure::Overlap(p[0] as usize));
    }
    let state = s.get_or_insert_with(L::State::default);
    let c = law.evaluate(&k, state, advance);
    let mut friction = Load::default();
    if let Some(inv_mu2) = inv_mu2 {
        friction.note_friction(&c, inv_mu2);
    }
    *out = PairOut {
        friction: friction.friction,
        force: c.force,
        torque1: c.torque1,
        torque2: c.torque2,
        viscous_force: c.viscous_force,
        viscous_torque1: c.viscous_torque1,
        viscous_torque2: c.viscous_torque2,
        slip: c.dissipation.slip(),
        was: out.was,
        touching: true,
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
