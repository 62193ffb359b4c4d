//! Contacts of the mobile bodies with the fixed bed and the walls: per-body Verlet candidate
//! lists made from the static grid, and the per-body kernel that evaluates them.

use entrain_contact::{Body, ContactLaw, Kinematics, PairMasses, Probe, Touch};
use glam::DVec3;

use crate::bodies::{Kin, Load};
use crate::parallel;
use crate::record::{ContactEvent, Partner};
use crate::{DemError, FixedSpheres, Wall};

/// Contact keys at or above this tag are walls (fixed sphere indices stay below 2³¹).
const WALL_TAG: u32 = 1 << 31;
/// Fixed-sphere candidates whose touches are found in one pass before their laws run.
const CHUNK: usize = 4;

/// A fixed sphere within reach + skin of a body, copied next to the history of their contact so
/// the step reads one contiguous record per candidate (no index into the bed, no history search).
#[derive(Debug, Clone, Copy)]
struct Near<S> {
    centre: DVec3,
    radius: f64,
    /// Index in the bed.
    index: u32,
    /// Whether the pair touched at the last evaluation, i.e. `state` is a live history.
    open: bool,
    state: S,
}

impl<S: Copy + Default> Near<S> {
    /// The history of the contact: the stored one while open, a fresh one otherwise.
    fn live(&self) -> S {
        if self.open { self.state } else { S::default() }
    }
}

/// One body's contacts with the fixed bed and the walls.
#[derive(Debug, Clone, Default)]
struct BodyContacts<S> {
    /// Fixed spheres within reach + skin, with their contact histories.
    near: Vec<Near<S>>,
    /// Where the list was made.
    listed_at: DVec3,
    /// History of open wall contacts (key: WALL_TAG | wall).
    walls: Vec<(u32, S)>,
    /// Keys touching at the last evaluation (kept only while contact events are recorded).
    touching: Vec<u32>,
    /// Whether `touching` is up to date: it is from the first evaluation that records events
    /// until recording stops.
    synced: bool,
    /// How many candidates were open at the last evaluation that recorded events, and the list
    /// they refer to (`listed` counts the rebuilds of `near`; `masked` is its value then).
    open_count: usize,
    listed: u64,
    masked: u64,
    /// How many of the keys in `touching` are walls (its tail).
    touching_walls: usize,
    /// Scratch for the keys touching now.
    now: Vec<u32>,
    /// Events of the last evaluation, drained in body order.
    events: Vec<(u32, bool)>,
}

impl<S: Copy + Default> BodyContacts<S> {
    /// The history of the contact with wall `w`, a fresh one when it is not open.
    fn wall_state(&self, w: usize) -> S {
        let key = WALL_TAG | w as u32;
        self.walls
            .iter()
            .find(|(k, _)| *k == key)
            .map_or_else(S::default, |(_, s)| *s)
    }

    /// Open contacts that carry history.
    fn open_with_history(&self) -> usize {
        self.near.iter().filter(|n| n.open).count() + self.walls.len()
    }
}

/// A candidate of a body's list: the fixed sphere and the contact's history.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Listed<S> {
    pub centre: DVec3,
    pub radius: f64,
    /// Whether the pair touched at the last evaluation (`state` is then live).
    pub open: bool,
    pub state: S,
}

/// The bed, the walls and every mobile body's contacts with them.
#[derive(Debug, Clone)]
pub(crate) struct BedContacts<S> {
    /// Shared between clones: it never changes, and a threshold search clones the settled
    /// engine for every trial.
    pub bed: std::sync::Arc<FixedSpheres>,
    pub walls: Vec<Wall>,
    /// Per mobile body.
    lists: Vec<BodyContacts<S>>,
}

/// What one evaluation of the bed contacts needs to read.
struct Scene<'a, L> {
    law: &'a L,
    bed: &'a FixedSpheres,
    walls: &'a [Wall],
    dt: f64,
    /// The step the contact histories advance by: dt, or 0 on a re-evaluation.
    advance: f64,
    time: f64,
    skin: f64,
    events: bool,
    /// 1/μ² of the law's Coulomb limit, for the friction ratio (0 for a frictionless law).
    inv_mu2: f64,
}

impl<S: Copy + Default + Send + Sync> BedContacts<S> {
    pub fn new(bed: FixedSpheres) -> Self {
        Self {
            bed: std::sync::Arc::new(bed),
            walls: vec![],
            lists: vec![],
        }
    }

    /// Room for one more mobile body, listed at its first evaluation.
    pub fn push_body(&mut self) {
        self.lists.push(BodyContacts {
            listed_at: DVec3::splat(f64::INFINITY),
            ..BodyContacts::default()
        });
    }

    /// Events stop being recorded: the lists of keys touching are not kept up to date any more.
    pub fn unsync(&mut self) {
        for c in &mut self.lists {
            c.synced = false;
        }
    }

    /// Has every candidate list redone at the next evaluation (the reach has changed).
    pub fn invalidate(&mut self) {
        for c in &mut self.lists {
            c.listed_at = DVec3::splat(f64::INFINITY);
        }
    }

    /// Length of body i's candidate list.
    pub fn candidates(&self, i: usize) -> usize {
        self.lists[i].near.len()
    }

    /// Open contacts of body i that carry history.
    pub fn open_with_history(&self, i: usize) -> usize {
        self.lists[i].open_with_history()
    }

    /// Bytes of one candidate record.
    pub fn bytes_per_candidate() -> usize {
        std::mem::size_of::<Near<S>>()
    }

    /// Heap bytes held by the lists and histories.
    pub fn heap_bytes(&self) -> usize {
        let lists: usize = self
            .lists
            .iter()
            .map(|c| {
                c.near.capacity() * std::mem::size_of::<Near<S>>()
                    + c.walls.capacity() * std::mem::size_of::<(u32, S)>()
                    + 4 * (c.touching.capacity() + c.now.capacity())
                    + c.events.capacity() * 8
            })
            .sum();
        self.lists.capacity() * std::mem::size_of::<BodyContacts<S>>() + lists
    }

    /// Body i's candidates in list order (what [`crate::lanes::Lanes`] steps side by side).
    pub fn listed(&self, i: usize) -> impl Iterator<Item = Listed<S>> + '_ {
        self.lists[i].near.iter().map(|n| Listed {
            centre: n.centre,
            radius: n.radius,
            open: n.open,
            state: n.state,
        })
    }

    /// Whether body i touched a wall at its last evaluation (a wall contact's history is open).
    pub fn touches_a_wall(&self, i: usize) -> bool {
        !self.lists[i].walls.is_empty()
    }

    /// Where body i's list was made.
    pub fn listed_at(&self, i: usize) -> DVec3 {
        self.lists[i].listed_at
    }

    /// Body i's candidates' contacts, in list order, as a step of its own would have left them.
    pub fn set_states(&mut self, i: usize, states: impl Iterator<Item = (bool, S)>) {
        for (n, (open, state)) in self.lists[i].near.iter_mut().zip(states) {
            n.open = open;
            n.state = state;
        }
    }

    /// Makes body i's list afresh at `a`, as an evaluation does when it has drifted half the
    /// skin (m).
    pub fn relist(&mut self, i: usize, a: &Body, skin: f64) {
        relist_in(&self.bed, skin, a, &mut self.lists[i]);
    }

    /// Every contact of body i (at `a`) open now, with its history: candidates, then walls.
    pub fn for_each_open_of(&self, i: usize, a: &Body, mut visit: impl FnMut(&Kinematics, &S)) {
        let c = &self.lists[i];
        for n in &c.near {
            if let Ok(Some(kin)) = Kinematics::sphere_fixed(a, n.centre, n.radius) {
                visit(&kin, &n.live());
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            if let Ok(Some(kin)) = wall.contact(a) {
                visit(&kin, &c.wall_state(w));
            }
        }
    }

    /// Evaluates every body against the bed and the walls, writing its loads afresh; the
    /// histories advance by `advance` (s). With `events`, the contacts opened and closed are
    /// appended to it, bodies in index order. An error names the lowest body that failed.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn evaluate<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        kin: &Kin<'_>,
        load: &mut [Load],
        (time, dt, advance): (f64, f64, f64),
        skin: f64,
        (track, friction): (bool, bool),
        events: Option<&mut Vec<ContactEvent>>,
    ) -> Result<(), DemError> {
        let scene = Scene {
            law,
            bed: &self.bed,
            walls: &self.walls,
            dt,
            advance,
            time,
            skin,
            events: events.is_some(),
            inv_mu2: law.friction().map_or(0.0, |mu| 1.0 / (mu * mu)),
        };
        // Chosen here, outside the body loop: a copy of the loop and its kernel for each pair of
        // switches, each lean (the account's and the ratio's work are compiled only into the
        // copies that keep them).
        match (track, friction) {
            (false, false) => each_body::<L, false, false>(&scene, &mut self.lists, kin, load),
            (true, false) => each_body::<L, true, false>(&scene, &mut self.lists, kin, load),
            (false, true) => each_body::<L, false, true>(&scene, &mut self.lists, kin, load),
            (true, true) => each_body::<L, true, true>(&scene, &mut self.lists, kin, load),
        }?;
        if let Some(log) = events {
            match &mut self.lists[..] {
                // The lone grain without the loop: its setup cost a run that records events
                // ~17 instructions a step (`examples/run_steps.rs` under callgrind).
                [one] => {
                    if !one.events.is_empty() {
                        drain_events(time, 0, one, log);
                    }
                }
                all => {
                    for (i, c) in all.iter_mut().enumerate() {
                        if !c.events.is_empty() {
                            drain_events(time, i, c, log);
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Body `i`'s events of the last evaluation, into the log at `time`.
#[cold]
#[inline(never)]
fn drain_events<S>(time: f64, i: usize, c: &mut BodyContacts<S>, log: &mut Vec<ContactEvent>) {
    for (key, opened) in c.events.drain(..) {
        let partner = if key >= WALL_TAG {
            Partner::Wall(key - WALL_TAG)
        } else {
            Partner::Fixed(key)
        };
        log.push(ContactEvent {
            time,
            body: i,
            partner,
            opened,
        });
    }
}

/// Every body against the bed and the walls, with one copy of the kernel.
#[inline(always)]
fn each_body<L: ContactLaw, const TRACK: bool, const FRICTION: bool>(
    scene: &Scene<'_, L>,
    lists: &mut [BodyContacts<L::State>],
    kin: &Kin<'_>,
    load: &mut [Load],
) -> Result<(), DemError> {
    let n = lists.len();
    if !parallel::parallel(n) {
        // On the calling thread, the loop itself: through the pieces' closure the lone grain's
        // step took 35 instructions more (`examples/pocket_steps.rs` under callgrind).
        return bodies_from::<L, TRACK, FRICTION>(scene, 0, lists, kin, load);
    }
    // In pieces of bodies, each the same loop: a piece's first failure is its lowest body's.
    parallel::try_for_pieces(n, 64, (lists, load), |start, (lists, load)| {
        bodies_from::<L, TRACK, FRICTION>(scene, start, lists, kin, load)
    })
}

/// Bodies `start..` (as many as `lists` has) against the bed and the walls, in order; stops at
/// the first that fails.
#[inline(always)]
fn bodies_from<L: ContactLaw, const TRACK: bool, const FRICTION: bool>(
    scene: &Scene<'_, L>,
    start: usize,
    lists: &mut [BodyContacts<L::State>],
    kin: &Kin<'_>,
    load: &mut [Load],
) -> Result<(), DemError> {
    for (k, (c, l)) in lists.iter_mut().zip(load.iter_mut()).enumerate() {
        let i = start + k;
        body_against_bed::<L, TRACK, FRICTION>(scene, i, &kin.body(i), c, l)?;
    }
    Ok(())
}

/// Makes a body's candidate list afresh from the static grid, carrying the histories of the
/// contacts that are open (their partners are within reach, so they are listed again).
#[cold]
#[inline(never)]
fn relist<L: ContactLaw>(scene: &Scene<'_, L>, a: &Body, c: &mut BodyContacts<L::State>) {
    relist_in(scene.bed, scene.skin, a, c);
}

/// [`relist`] against `bed` with the Verlet skin `skin` (m).
fn relist_in<S: Copy + Default>(bed: &FixedSpheres, skin: f64, a: &Body, c: &mut BodyContacts<S>) {
    let scene = (bed, skin);
    let reach = a.radius + bed.max_radius + skin;
    let (centres, radii) = (&bed.centres, &bed.radii);
    let old = std::mem::take(&mut c.near);
    let list = &mut c.near;
    scene.0.grid.query(a.position, reach, |j| {
        let (centre, radius) = (centres[j], radii[j]);
        let j = j as u32;
        let r = a.radius + radius + scene.1;
        if (centre - a.position).length_squared() < r * r {
            let kept = old.iter().find(|n| n.open && n.index == j);
            list.push(Near {
                centre,
                radius,
                index: j,
                open: kept.is_some(),
                state: kept.map(|n| n.state).unwrap_or_default(),
            });
        }
    });
    c.listed_at = a.position;
    c.listed += 1;
}

/// One body against the fixed bed and the walls: refresh the candidates if it has drifted half
/// the skin, evaluate every touching pair with its history, note events when asked.
#[inline(always)]
fn body_against_bed<L: ContactLaw, const TRACK: bool, const FRICTION: bool>(
    scene: &Scene<'_, L>,
    i: usize,
    a: &Body,
    c: &mut BodyContacts<L::State>,
    load: &mut Load,
) -> Result<(), DemError> {
    if a.inv_mass == 0.0 {
        // An infinite mass (infinite density) is no mobile body: refused as the general
        // sphere–sphere contact refuses two fixed bodies.
        return Err(entrain_contact::ContactError::BothFixed.into());
    }
    let half = 0.5 * scene.skin;
    if (a.position - c.listed_at).length_squared() > half * half {
        relist(scene, a, c);
    }
    // Summed in locals and stored once: through `load` every term would be a load and a store.
    let mut acc = Load::default();
    if scene.events {
        c.now.clear();
    }
    // Every contact of this body with the bed and the walls has the same masses (a mobile body
    // against a fixed one), so the law's coefficients (its dashpots' square roots) are worked
    // out once here instead of in every contact.
    let coefficients = scene
        .law
        .coefficients(PairMasses::against_fixed(a.inv_mass));
    let open = fixed_spheres::<L, TRACK, FRICTION>(scene, i, a, &coefficients, c, &mut acc)?;
    walls::<L, TRACK, FRICTION>(scene, i, a, &coefficients, c, &mut acc)?;
    *load = acc;
    if scene.events {
        note_events(c, open, !scene.walls.is_empty());
    }
    Ok(())
}

/// The overlap beyond which a step is taken to have gone unstable.
fn too_deep(scene: &Scene<'_, impl ContactLaw>, i: usize) -> DemError {
    DemError::Unstable {
        body: i,
        time: scene.time,
        what: "overlap beyond 10 % of a radius",
        dt: scene.dt,
    }
}

/// The candidates of [`body_against_bed`]. Returns how many are open now and whether any of
/// them opened: what [`note_events`] needs to know that nothing changed without a look at every
/// candidate (a count per touching candidate and a flag set where a contact opens cost the
/// step nothing measurable; the look cost a run that records events ~80 instructions a step).
#[inline(always)]
fn fixed_spheres<L: ContactLaw, const TRACK: bool, const FRICTION: bool>(
    scene: &Scene<'_, L>,
    i: usize,
    a: &Body,
    coefficients: &L::Coefficients,
    c: &mut BodyContacts<L::State>,
    acc: &mut Load,
) -> Result<(usize, bool), DemError> {
    // Two passes per chunk of candidates: first every touch (a square root and a division
    // each, whose latencies then overlap), then the laws. In one pass each contact waits on its
    // own square root before the next can start: 8 % slower (`examples/pocket_steps.rs`).
    // Too deep past 10 % of the smaller radius: δ > 0.1 min(r_a, r_n) is δ > 0.1 r_a or
    // δ > 0.1 r_n (scaling by 0.1 keeps the order, and a NaN radius drops out of both forms).
    let deep_a = 0.1 * a.radius;
    let (mut open, mut opened) = (0, false);
    for chunk in c.near.chunks_mut(CHUNK) {
        let mut touch = [Touch::default(); CHUNK];
        let mut touching = [false; CHUNK];
        let (mut coincident, mut deep) = (false, false);
        for (k, n) in chunk.iter().enumerate() {
            let probe = Probe::spheres(a.position, a.radius, n.centre, n.radius);
            touch[k] = probe.touch;
            touching[k] = probe.touching();
            coincident |= probe.coincident();
            let overlap = probe.touch.overlap;
            deep |= touching[k] && (overlap > deep_a || overlap > 0.1 * n.radius);
        }
        if coincident {
            return Err(entrain_contact::ContactError::CoincidentCentres.into());
        }
        if deep {
            return Err(too_deep(scene, i));
        }
        for (k, n) in chunk.iter_mut().enumerate() {
            if !touching[k] {
                // Closed (or never open): the history is dropped, so a new contact starts afresh.
                n.open = false;
                continue;
            }
            let kin = Kinematics::sphere_fixed_at(a, n.radius, &touch[k]);
            open += 1;
            if !n.open {
                n.state = L::State::default();
                n.open = true;
                opened = true;
            }
            let out = scene
                .law
                .evaluate_with(&kin, coefficients, &mut n.state, scene.advance);
            acc.add::<TRACK>(&out);
            if FRICTION {
                acc.note_friction(&out, scene.inv_mu2);
            }
        }
    }
    Ok((open, opened))
}

/// The walls of [`body_against_bed`].
#[inline(always)]
fn walls<L: ContactLaw, const TRACK: bool, const FRICTION: bool>(
    scene: &Scene<'_, L>,
    i: usize,
    a: &Body,
    coefficients: &L::Coefficients,
    c: &mut BodyContacts<L::State>,
    acc: &mut Load,
) -> Result<(), DemError> {
    for (w, wall) in scene.walls.iter().enumerate() {
        let key = WALL_TAG | w as u32;
        let Some(kin) = wall.contact(a)? else {
            if L::HAS_HISTORY
                && let Some(slot) = c.walls.iter().position(|(k, _)| *k == key)
            {
                c.walls.swap_remove(slot);
            }
            continue;
        };
        if kin.overlap > 0.1 * kin.radius1.min(kin.radius2) {
            return Err(too_deep(scene, i));
        }
        let out = if L::HAS_HISTORY {
            let slot = match c.walls.iter().position(|(k, _)| *k == key) {
                Some(s) => s,
                None => {
                    c.walls.push((key, L::State::default()));
                    c.walls.len() - 1
                }
            };
            scene
                .law
                .evaluate_with(&kin, coefficients, &mut c.walls[slot].1, scene.advance)
        } else {
            let mut s = L::State::default();
            scene
                .law
                .evaluate_with(&kin, coefficients, &mut s, scene.advance)
        };
        acc.add::<TRACK>(&out);
        if FRICTION {
            acc.note_friction(&out, scene.inv_mu2);
        }
        if scene.events {
            c.now.push(key);
        }
    }
    Ok(())
}

/// The events of one evaluation: the keys touching now against those touching before, both
/// sorted. `now` holds the walls touching now; `(open, opened)` is what [`fixed_spheres`] says
/// of the candidates. When the candidates open now are those of the last evaluation and so are
/// the walls, there is nothing to note, and nothing to sort: over the same list, with none
/// opened, those open now are among those open before, so as many means the same ones.
/// `walls`: whether the scene has walls (with none, `now` and the tail are empty and need no
/// look).
#[inline(always)]
fn note_events<S: Copy + Default>(
    c: &mut BodyContacts<S>,
    (open, opened): (usize, bool),
    walls: bool,
) {
    let same = !opened && open == c.open_count && c.listed == c.masked && c.synced;
    c.open_count = open;
    c.masked = c.listed;
    if !(same && (!walls || same_walls(c))) {
        note_changes(c);
    }
}

/// Whether the walls touching now (`now`) are those touching at the last evaluation: the tail
/// of the sorted keys (`now` has them in wall order, which is key order).
#[inline(always)]
fn same_walls<S>(c: &BodyContacts<S>) -> bool {
    c.now.len() == c.touching_walls
        && c.touching[c.touching.len() - c.touching_walls..]
            .iter()
            .zip(&c.now)
            .all(|(a, b)| a == b)
}

/// [`note_events`] once something changed: every key touching now, sorted, merged with those
/// touching before.
#[cold]
#[inline(never)]
fn note_changes<S: Copy + Default>(c: &mut BodyContacts<S>) {
    c.synced = true;
    // The sphere contacts open now (walls are in `now` already).
    c.now
        .extend(c.near.iter().filter(|n| n.open).map(|n| n.index));
    c.now.sort_unstable();
    let (mut x, mut y) = (0, 0);
    let (old, now) = (&c.touching, &c.now);
    while x < old.len() || y < now.len() {
        if y == now.len() || (x < old.len() && old[x] < now[y]) {
            c.events.push((old[x], false));
            x += 1;
        } else if x == old.len() || now[y] < old[x] {
            c.events.push((now[y], true));
            y += 1;
        } else {
            x += 1;
            y += 1;
        }
    }
    std::mem::swap(&mut c.touching, &mut c.now);
    c.touching_walls = c.touching.len() - c.touching.partition_point(|&k| k < WALL_TAG);
}
