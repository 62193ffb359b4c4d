//! Mobile–mobile contacts: a Verlet pair list over a dynamic uniform grid, rebuilt only after
//! some body has drifted half the skin since the last build, with each pair's contact history
//! carried over from one build to the next; the pair-force kernel, and the per-body gather that
//! sums each body's pairs in one order whatever the thread count.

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
    cell_of: Vec<u32>,
    starts: Vec<u32>,
    items: Vec<u32>,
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
            cell_of: vec![],
            starts: vec![],
            items: vec![],
            fresh: vec![],
            fresh_state: vec![],
            offsets: vec![],
            entries: vec![],
            dropped_open: vec![],
            rebuilds: 0,
        }
    }
}

/// The cells of a rebuild: a uniform grid over the bodies' bounding box.
struct Cells {
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
}

impl Cells {
    /// Cells of 2 r_max + skin, coarsened until there are at most ~2n of them: bodies spread far
    /// apart would make a fine grid huge.
    fn around(position: &[DVec3], radius: &[f64], skin: f64) -> Self {
        let r_max = radius.iter().fold(0.0_f64, |m, &r| m.max(r));
        let mut cell = 2.0 * r_max + skin;
        let (mut lo, mut hi) = (position[0], position[0]);
        for p in position {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let dims_for = |cell: f64| {
            let e = (hi - lo) / cell;
            [e.x as usize + 1, e.y as usize + 1, e.z as usize + 1]
        };
        let mut dims = dims_for(cell);
        let n = position.len();
        while (dims[0] as u128) * (dims[1] as u128) * (dims[2] as u128) > 2 * n as u128 + 64 {
            cell *= 1.5;
            dims = dims_for(cell);
        }
        Self { lo, cell, dims }
    }

    fn coord(&self, p: DVec3) -> [usize; 3] {
        let q = (p - self.lo) / self.cell;
        [
            (q.x as usize).min(self.dims[0] - 1),
            (q.y as usize).min(self.dims[1] - 1),
            (q.z as usize).min(self.dims[2] - 1),
        ]
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    fn count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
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
            let cells = Cells::around(position, radius, skin);
            self.bin(&cells, position);
            self.scan(&cells, position, radius, skin);
            self.fresh.sort_unstable();
        }
        self.carry_histories();
        self.index_bodies(n);
    }

    /// Counting sort of the bodies into the cells, in index order inside each cell.
    fn bin(&mut self, cells: &Cells, position: &[DVec3]) {
        let n_cells = cells.count();
        self.starts.clear();
        self.starts.resize(n_cells + 1, 0);
        self.cell_of.clear();
        for p in position {
            let k = cells.flat(cells.coord(*p));
            self.cell_of.push(k as u32);
            self.starts[k + 1] += 1;
        }
        for k in 1..=n_cells {
            self.starts[k] += self.starts[k - 1];
        }
        self.items.clear();
        self.items.resize(position.len(), 0);
        let mut fill: Vec<u32> = self.starts[..n_cells].to_vec();
        for (i, &k) in self.cell_of.iter().enumerate() {
            self.items[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
    }

    /// Every pair within reach, from each body's cell and its 26 neighbours, into `fresh`.
    fn scan(&mut self, cells: &Cells, position: &[DVec3], radius: &[f64], skin: f64) {
        let dims = cells.dims.map(|d| d as i64);
        for i in 0..position.len() {
            let c = cells.coord(position[i]);
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (x, y, z) = (c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz);
                        if x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2] {
                            continue;
                        }
                        let k = cells.flat([x as usize, y as usize, z as usize]);
                        let (a, b) = (self.starts[k] as usize, self.starts[k + 1] as usize);
                        for &j in &self.items[a..b] {
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            let reach = radius[i] + radius[j] + skin;
                            if (position[j] - position[i]).length_squared() < reach * reach {
                                self.fresh.push([i as u32, j as u32]);
                            }
                        }
                    }
                }
            }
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
            + 4 * (self.cell_of.capacity() + self.starts.capacity() + self.items.capacity())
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
    /// advance by `advance` (s). With `events`, the pairs opened and closed are appended to it.
    pub fn evaluate<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        kin: &Kin<'_>,
        load: &mut [Load],
        (time, dt, advance): (f64, f64, f64),
        skin: f64,
        events: Option<&mut Vec<ContactEvent>>,
    ) -> Result<(), DemError> {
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
            pair(law, kin, advance, p, s, out)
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
    *out = PairOut {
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
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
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
