//! Placing a grain: choosing its pocket, resolving the flow on it (the downstream edge or
//! vertex) and following the chain of pockets downstream, clear of the walls.

use glam::{DVec2, DVec3};

use crate::bed::Bed;
use crate::error::{self, BedError, Result};
use crate::overlap::wall_penetration;
use crate::pocket::{ChainLink, Downstream, Placement, Pocket, RAY_TOLERANCE};
use crate::spec::{Flow, PlacementSpec, PocketChoice};

/// The field of a placement's grain diameter, named by errors of the pocket search.
const GRAIN: &str = "placement.grain_diameter";
/// The field of a placement's chosen supports.
const SUPPORTS: &str = "placement.pocket.Supports";

impl Bed {
    /// Places a grain as `spec` says: finds the pockets, chooses one, resolves the flow, and
    /// follows the chain downstream (refusing a chain shorter than `spec.pockets_downstream`).
    pub fn place(&self, spec: &PlacementSpec) -> Result<Placement> {
        spec.validate()?;
        let pockets = self.pockets_for(spec)?;
        self.place_in(&pockets, spec)
    }

    /// [`Bed::pockets`] for a placement; when there are none and the placement names three
    /// supports, the error says why those three do not hold the grain.
    pub(crate) fn pockets_for(&self, spec: &PlacementSpec) -> Result<Vec<Pocket>> {
        match self.pockets_named(spec.grain_diameter, GRAIN) {
            Err(e @ BedError::NoPocket { .. }) => match spec.pocket {
                PocketChoice::Supports(mut s) => {
                    s.sort_unstable();
                    self.rest_position_named(s, spec.grain_diameter, GRAIN, SUPPORTS)?;
                    Err(e)
                }
                _ => Err(e),
            },
            other => other,
        }
    }

    /// [`Bed::place`] with the pockets for `spec.grain_diameter` already found.
    pub(crate) fn place_in(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<Placement> {
        let (
            index,
            FlowAt {
                u,
                downstream,
                t_exit,
                scale,
            },
        ) = match spec.pocket {
            // The most central pocket on which the flow is unambiguous: e.g. the default
            // `PerpendicularToEdge(near_deg: 90.0)` ties on every `PlusY` pocket of a layer, so
            // on a layer whose central pocket is `PlusY` the nearest `MinusY` one is taken.
            PocketChoice::Central => {
                let order = self.central_order(pockets, spec)?;
                let mut first_err = None;
                let mut found = None;
                for (_, i) in order {
                    match resolve_flow(pockets, i, spec.flow) {
                        Ok(f) => {
                            found = Some((i, f));
                            break;
                        }
                        Err(e) => {
                            first_err.get_or_insert(e);
                        }
                    }
                }
                match (found, first_err) {
                    (Some(f), _) => f,
                    (None, Some(e)) => return Err(e),
                    // `central_order` is never empty.
                    (None, None) => return Err(self.no_orientation(spec)),
                }
            }
            _ => {
                let index = self.choose(pockets, spec)?;
                (index, resolve_flow(pockets, index, spec.flow)?)
            }
        };
        let pocket = pockets[index];
        let p = pocket.rest.truncate();
        // The grain must fit at rest, against the walls too: in the start pocket, and along the
        // chain, which ends before the first pocket where a wall is in the way.
        let r1 = 0.5 * spec.grain_diameter;
        let in_wall = |c: DVec3| {
            self.walls
                .iter()
                .enumerate()
                .find_map(|(w, wall)| wall_penetration(wall, c, r1).map(|depth| (w, depth)))
        };
        if let Some((wall, depth)) = in_wall(pocket.rest) {
            return Err(BedError::GrainInWall {
                pocket: index,
                link: None,
                wall,
                depth,
                grain_diameter: spec.grain_diameter,
            });
        }
        let mut chain = chain(pockets, index, p, u, t_exit, scale)?;
        if let Some((k, (wall, depth))) = chain
            .iter()
            .enumerate()
            .find_map(|(k, l)| in_wall(l.rest).map(|hit| (k, hit)))
        {
            if k < spec.pockets_downstream {
                return Err(BedError::GrainInWall {
                    pocket: chain[k].pocket,
                    link: Some(k),
                    wall,
                    depth,
                    grain_diameter: spec.grain_diameter,
                });
            }
            chain.truncate(k);
        }
        if chain.len() < spec.pockets_downstream {
            return Err(BedError::BedTooSmall {
                pocket: index,
                requested: spec.pockets_downstream,
                available: chain.len(),
            });
        }
        Ok(Placement {
            spec: spec.clone(),
            pocket_index: index,
            pocket,
            // + 0.0 turns a −0.0 component into +0.0.
            flow: u.extend(0.0) + DVec3::ZERO,
            downstream,
            chain,
        })
    }

    /// Pockets of the requested orientation by horizontal distance of their resting centre to
    /// the centre of the box around all resting centres, nearest first (ties: lower index), as
    /// (squared distance, index). Never empty on success.
    fn central_order(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<Vec<(f64, usize)>> {
        let (lo, hi) = pockets.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), q| (lo.min(q.rest.truncate()), hi.max(q.rest.truncate())),
        );
        let centre = 0.5 * lo + 0.5 * hi;
        let mut order: Vec<(f64, usize)> = Vec::new();
        error::reserve_exact(
            &mut order,
            pockets.len(),
            || "placement.pocket".into(),
            "the pockets in order of distance from the centre",
        )?;
        order.extend(
            (0..pockets.len())
                .filter(|&i| spec.orientation.is_none_or(|o| pockets[i].orientation == o))
                .map(|i| ((pockets[i].rest.truncate() - centre).length_squared(), i)),
        );
        if order.is_empty() {
            return Err(self.no_orientation(spec));
        }
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        Ok(order)
    }

    fn no_orientation(&self, spec: &PlacementSpec) -> BedError {
        BedError::NoSuchPocket {
            field: "placement.orientation".into(),
            message: format!(
                "no pocket has orientation {:?} for a grain of diameter {:?} m",
                spec.orientation, spec.grain_diameter
            ),
        }
    }

    /// The index of the pocket `spec.pocket` designates.
    fn choose(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<usize> {
        let n = pockets.len();
        let d = spec.grain_diameter;
        let filtered = |i: &usize| {
            spec.orientation
                .is_none_or(|o| pockets[*i].orientation == o)
        };
        let nearest = |target: DVec2| -> Result<usize> {
            (0..n)
                .filter(filtered)
                .min_by(|&a, &b| {
                    let da = (pockets[a].rest.truncate() - target).length_squared();
                    let db = (pockets[b].rest.truncate() - target).length_squared();
                    da.total_cmp(&db)
                })
                .ok_or_else(|| BedError::NoSuchPocket {
                    field: "placement.orientation".into(),
                    message: format!(
                        "no pocket has orientation {:?} for a grain of diameter {d:?} m",
                        spec.orientation
                    ),
                })
        };
        match spec.pocket {
            PocketChoice::Index(i) if i < n => Ok(i),
            PocketChoice::Index(i) => Err(BedError::NoSuchPocket {
                field: "placement.pocket".into(),
                message: format!(
                    "Index({i}): the bed has {n} pockets for a grain of diameter {d:?} m (indices 0 to {})",
                    n - 1
                ),
            }),
            PocketChoice::Nearest(p) => nearest(p.truncate()),
            PocketChoice::Central => Ok(self.central_order(pockets, spec)?[0].1),
            PocketChoice::Supports(s) => {
                let mut sorted = s;
                sorted.sort_unstable();
                if let Some(i) = pockets.iter().position(|q| q.supports == sorted) {
                    return Ok(i);
                }
                // Not a pocket: say why, with the same checks the enumeration made.
                self.rest_position_named(sorted, d, GRAIN, SUPPORTS)
                    .and_then(|_| {
                        Err(BedError::NoSuchPocket {
                            field: SUPPORTS.into(),
                            message: format!(
                                "fixed spheres {sorted:?} are not mutual neighbours for a grain of diameter {d:?} m"
                            ),
                        })
                    })
            }
        }
    }
}

/// The pockets the ray p + s u (s > 0) crosses after leaving the start pocket at `t_exit`, each
/// entered where the previous is left (within [`RAY_TOLERANCE`] × `scale`).
fn chain(
    pockets: &[Pocket],
    start: usize,
    p: DVec2,
    u: DVec2,
    t_exit: f64,
    scale: f64,
) -> Result<Vec<ChainLink>> {
    let eps = RAY_TOLERANCE * scale;
    // As many as the pockets the ray crosses: up to all of them on a long bed.
    let field = || "placement.flow".to_owned();
    // The parameter interval of the ray inside each pocket's triangle (seen from above).
    let mut spans: Vec<(f64, f64, usize)> = Vec::new();
    for (q, pocket) in pockets.iter().enumerate() {
        if q == start {
            continue;
        }
        let t = pocket.centres.map(|c| c.truncate());
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        for e in 0..3 {
            let (a, b) = (t[(e + 1) % 3], t[(e + 2) % 3]);
            let mut n = (b - a).perp();
            if (t[e] - a).dot(n) < 0.0 {
                n = -n;
            }
            // Inside: (p + s u − a)·n ≥ 0, n pointing inwards.
            let (c0, c1) = ((p - a).dot(n), u.dot(n));
            if c1.abs() <= f64::MIN_POSITIVE {
                if c0 < 0.0 {
                    hi = f64::NEG_INFINITY;
                }
            } else if c1 > 0.0 {
                lo = lo.max(-c0 / c1);
            } else {
                hi = hi.min(-c0 / c1);
            }
        }
        if hi - lo > eps && hi > t_exit + eps {
            error::push(
                &mut spans,
                (lo, hi, q),
                field,
                "the pockets along the flow (24 bytes each)",
            )?;
        }
    }
    let mut links = Vec::new();
    let mut at = t_exit;
    loop {
        let next = spans
            .iter()
            .filter(|s| s.0 <= at + eps && s.1 > at + eps)
            .min_by(|a, b| (at - a.0).abs().total_cmp(&(at - b.0).abs()));
        match next {
            Some(&(_, hi, q)) => {
                let rest = pockets[q].rest;
                error::push(
                    &mut links,
                    ChainLink {
                        pocket: q,
                        rest,
                        distance: (rest.truncate() - p).dot(u),
                    },
                    field,
                    "the chain of pockets downstream (40 bytes each)",
                )?;
                at = hi;
            }
            None => break,
        }
    }
    Ok(links)
}

/// The flow resolved on one pocket: direction, downstream side, where the ray leaves the
/// triangle, and the triangle's mean edge length.
struct FlowAt {
    u: DVec2,
    downstream: Downstream,
    t_exit: f64,
    scale: f64,
}

/// Resolves `flow` on pocket `index`: the direction, and where the ray from the resting centre
/// leaves the pocket's triangle. A tie between two edges or supports is `AmbiguousFlow`.
fn resolve_flow(pockets: &[Pocket], index: usize, flow: Flow) -> Result<FlowAt> {
    let pocket = pockets[index];
    let p = pocket.rest.truncate();
    let t = pocket.centres.map(|c| c.truncate());
    let scale = ((t[1] - t[0]).length() + (t[2] - t[1]).length() + (t[0] - t[2]).length()) / 3.0;
    // Outward normal (seen from above) of the edge opposite corner e.
    let normal = |e: usize| {
        let (a, b) = (t[(e + 1) % 3], t[(e + 2) % 3]);
        let n = (b - a).perp().normalize();
        if (t[e] - a).dot(n) > 0.0 { -n } else { n }
    };
    let pick = |scores: [f64; 3], what: &str| -> Result<usize> {
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
        if scores[order[0]] - scores[order[1]] <= RAY_TOLERANCE {
            return Err(BedError::AmbiguousFlow {
                message: format!(
                    "two {what}s of pocket {index} (supports {:?}) are equally near the direction asked for; change near_deg or choose a pocket of the other orientation",
                    pocket.supports
                ),
            });
        }
        Ok(order[0])
    };
    let dir = |deg: f64| {
        let (s, c) = deg.to_radians().sin_cos();
        DVec2::new(c, s)
    };
    let u = match flow {
        Flow::Angle { deg } => dir(deg),
        Flow::PerpendicularToEdge { near_deg } => {
            let want = dir(near_deg);
            let e = pick([0, 1, 2].map(|e| normal(e).dot(want)), "edge")?;
            normal(e)
        }
        Flow::TowardsVertex { near_deg } => {
            let want = dir(near_deg);
            let to = [0, 1, 2].map(|m| (t[m] - p).normalize());
            to[pick(to.map(|v| v.dot(want)), "support")?]
        }
    };
    // Where the ray p + s u leaves the triangle: the nearest edge line it crosses outwards.
    let mut exits: Vec<(f64, usize)> = (0..3)
        .filter_map(|e| {
            let n = normal(e);
            let un = u.dot(n);
            (un > 0.0).then(|| ((t[(e + 1) % 3] - p).dot(n) / un, e))
        })
        .collect();
    exits.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(&(t_exit, e0)) = exits.first() else {
        return Err(BedError::Invalid {
            field: "placement.flow".into(),
            message: format!("the flow leaves no edge of pocket {index}"),
        });
    };
    if t_exit <= RAY_TOLERANCE * scale {
        // The grain is on this triangle's edge: a pocket on four or more supports (e.g. a
        // square bed), represented by one triangle of them, and the flow crosses the
        // triangle's inner edge — no pivot pair of the triangle is downstream.
        return Err(BedError::Invalid {
            field: "placement.flow".into(),
            message: format!(
                "pocket {index} holds the grain on more than three supports and the flow leaves its triangle {:?} through the edge the grain sits on, inside the pocket; choose another flow (e.g. Angle across an outer edge of that triangle) or another pocket",
                pocket.supports
            ),
        });
    }
    let downstream = match exits.get(1) {
        Some(&(t1, e1)) if t1 - t_exit <= RAY_TOLERANCE * scale => Downstream::Vertex {
            support: 3 - e0 - e1,
        },
        _ => {
            let (a, b) = ((e0 + 1) % 3, (e0 + 2) % 3);
            Downstream::Edge {
                supports: [a.min(b), a.max(b)],
            }
        }
    };
    Ok(FlowAt {
        u,
        downstream,
        t_exit,
        scale,
    })
}
