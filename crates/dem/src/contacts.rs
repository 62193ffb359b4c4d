//! Both kinds of contact together: with the bed and walls, and between mobile bodies; the Verlet
//! skin their lists share, the contact-event log, and every contact open now.

use entrain_contact::{ContactLaw, Kinematics};

use crate::bed_contacts::BedContacts;
use crate::bodies::Bodies;
use crate::pair_contacts::PairContacts;
use crate::parallel;
use crate::record::ContactEvent;
use crate::{DemError, FixedSpheres};

/// The contacts of the mobile bodies.
#[derive(Debug, Clone)]
pub(crate) struct Contacts<S> {
    pub bed: BedContacts<S>,
    pub pairs: PairContacts<S>,
    skin: f64,
    /// Whether the skin was set by hand (it then no longer follows the radii).
    skin_set: bool,
    /// Whether evaluations log contact events ([`Contacts::record_events`] switches it).
    record_events: bool,
    /// Events logged since last drained.
    pub events: Vec<ContactEvent>,
}

impl<S: Copy + Default + Send + Sync> Contacts<S> {
    /// No mobile body yet; the skin 0.1 of the largest bed radius.
    pub fn new(bed: FixedSpheres) -> Self {
        let skin = 0.1 * bed.max_radius.max(1e-12);
        Self {
            bed: BedContacts::new(bed),
            pairs: PairContacts::default(),
            skin,
            skin_set: false,
            record_events: false,
            events: vec![],
        }
    }

    /// Room for one more mobile body of this radius.
    pub fn push_body(&mut self, radius: f64) {
        self.bed.push_body();
        // Mobile spheres may be larger than any bed sphere: the default skin follows the
        // largest, and every list made with the old reach is redone.
        if !self.skin_set && 0.1 * radius > self.skin {
            self.skin = 0.1 * radius;
            self.invalidate();
        }
    }

    /// Switches the logging of contact events; while off, the keys touching are not kept.
    pub fn record_events(&mut self, on: bool) {
        if !on {
            self.bed.unsync();
        }
        self.record_events = on;
    }

    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Sets the skin by hand (finite and > 0); every list is redone with the new reach.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), DemError> {
        self.skin = entrain_base::check::positive(skin).map_err(|_| DemError::BadInput {
            field: "skin",
            value: skin,
            valid: "finite and > 0 m",
        })?;
        self.skin_set = true;
        self.invalidate();
        Ok(())
    }

    /// Has every neighbour list redone at the next evaluation (the reach has changed).
    fn invalidate(&mut self) {
        self.bed.invalidate();
        self.pairs.list.invalidate();
    }

    /// Heap bytes held by the lists, histories and pair outputs.
    pub fn heap_bytes(&self) -> usize {
        self.bed.heap_bytes() + self.pairs.heap_bytes()
    }

    /// Every contact open now, as (body, mobile partner, kinematics, history): each body's bed
    /// candidates and walls in body order, then the mobile pairs.
    pub fn for_each_open(
        &self,
        bodies: &Bodies,
        mut visit: impl FnMut(usize, Option<usize>, &Kinematics, &S),
    ) {
        for i in 0..bodies.len() {
            let a = bodies.body(i);
            self.bed
                .for_each_open_of(i, &a, |kin, s| visit(i, None, kin, s));
        }
        self.pairs
            .for_each_open(&bodies.kin(), None, |i, j, kin, s| {
                visit(i, Some(j), kin, s)
            });
    }

    /// Every contact of body i open now, with its history.
    pub fn for_each_open_of(
        &self,
        i: usize,
        bodies: &Bodies,
        mut visit: impl FnMut(&Kinematics, &S),
    ) {
        self.bed.for_each_open_of(i, &bodies.body(i), &mut visit);
        self.pairs
            .for_each_open(&bodies.kin(), Some(i), |_, _, kin, s| visit(kin, s));
    }

    /// Evaluates every contact into the bodies' loads (written afresh); the histories advance
    /// by `advance`, and `time` and `dt` name an instability. `moved`: whether some body has
    /// moved half the skin since the pair list was made, when the drift has tested it.
    #[inline(always)]
    pub fn evaluate<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        bodies: &mut Bodies,
        clock: (f64, f64, f64),
        (track, friction): (bool, bool),
        moved: Option<bool>,
    ) -> Result<(), DemError> {
        let n = bodies.len();
        if n >= 2 && parallel::parallel(n) {
            return self.side_by_side(law, bodies, clock, (track, friction), moved);
        }
        let (kin, load) = bodies.split();
        let mut events = self.record_events.then_some(&mut self.events);
        self.bed.evaluate(
            law,
            &kin,
            load,
            clock,
            self.skin,
            (track, friction),
            events.as_deref_mut(),
        )?;
        if n >= 2 {
            let skin = (self.skin, moved);
            self.pairs
                .evaluate(law, &kin, load, clock, skin, (track, friction), events)?;
        }
        Ok(())
    }

    /// [`Contacts::evaluate`] of a scene of one body: the bed and the walls, no pairs.
    #[inline(always)]
    pub fn evaluate_alone<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        bodies: &mut Bodies,
        clock: (f64, f64, f64),
        switches: (bool, bool),
    ) -> Result<(), DemError> {
        let (kin, load) = bodies.split();
        let events = self.record_events.then_some(&mut self.events);
        self.bed
            .evaluate(law, &kin, load, clock, self.skin, switches, events)
    }

    /// [`Contacts::evaluate`] on rayon: the bed's contacts and the pairs' evaluation side by
    /// side, and only the pairs' additions into the loads wait for both: one fork and join a
    /// step fewer. The errors are reported as in sequence: the bed's first. Out of line: inlined,
    /// it cost the lone grain's step (which never takes it) 20 instructions
    /// (`examples/pocket_steps.rs` under callgrind: 1,696.8 against 1,676.8).
    #[inline(never)]
    fn side_by_side<L: ContactLaw<State = S>>(
        &mut self,
        law: &L,
        bodies: &mut Bodies,
        clock: (f64, f64, f64),
        switches: (bool, bool),
        moved: Option<bool>,
    ) -> Result<(), DemError> {
        let (kin, load) = bodies.split();
        let mut events = self.record_events.then_some(&mut self.events);
        let (bed, pairs, skin) = (&mut self.bed, &mut self.pairs, self.skin);
        let (on_bed, on_pairs) = rayon::join(
            || {
                bed.evaluate(
                    law,
                    &kin,
                    load,
                    clock,
                    skin,
                    switches,
                    events.as_deref_mut(),
                )
            },
            || pairs.evaluate_apart(law, &kin, clock, (skin, moved), switches),
        );
        on_bed?;
        on_pairs?;
        pairs.add_apart(load, clock.0, switches, events);
        Ok(())
    }
}
