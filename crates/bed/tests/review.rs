//! Regression tests for the review of the bed crate: each test pins one defect the review found.

mod common;

use common::data;
use entrain_bed::{BedError, load};

/// Loads a file that must not panic; returns the result.
fn try_load(name: &str) -> Result<entrain_bed::Bed, BedError> {
    load(data(name))
}

// ---- 1. Finite input whose geometry overflows f64 ----
//
// These inputs were accepted when only finiteness was checked, and had to be built without a
// panic. Every coordinate and length is now bounded by the box of ±1e6 m (issue 17: "a wall
// centred at x = 1e308 passes check and fails later"), so each is refused at the field that
// leaves it, with its line and column; what is laid out beyond the box from fields inside it is
// refused naming the sphere.

/// The field, line and column of a refused file.
fn refused_at(name: &str) -> (String, usize, usize) {
    match try_load(name) {
        Err(BedError::At {
            line,
            column,
            source,
            ..
        }) => (source.field().unwrap_or("").to_owned(), line, column),
        Err(e) => panic!("{name}: expected a located error, got {e:?}"),
        Ok(bed) => panic!("{name}: built {} spheres", bed.fixed.len()),
    }
}

#[test]
fn centres_spread_over_more_than_the_f64_range_are_refused_at_the_centre() {
    // Two finite centres 2e308 m apart: outside the box.
    let (field, line, _) = refused_at("huge_spread.ron");
    assert_eq!(
        (field.as_str(), line),
        ("pieces[0].kind.Spheres.spheres[0].centre", 4)
    );
}

#[test]
fn a_gap_beyond_the_box_is_refused_at_the_gap() {
    let (field, line, _) = refused_at("huge_gap.ron");
    assert_eq!((field.as_str(), line), ("pieces[0].kind.HexLayer.gap", 3));
    let msg = try_load("huge_gap.ron").unwrap_err().to_string();
    assert!(
        msg.contains("huge_gap.ron:3:") && msg.contains("<= 1e6 m"),
        "{msg}"
    );
}

#[test]
fn a_layer_laid_out_beyond_the_box_names_the_piece_and_sphere() {
    let e = try_load("layout_outside_box.ron").expect_err("x = 1.2e6 m");
    match e.root() {
        BedError::BadVector { field, value, .. } => {
            assert!(field.starts_with("pieces[0].sphere[2]"), "{field}");
            assert!(field.ends_with(".centre"), "{field}");
            assert_eq!(value[0], 2.0 * (1.0 + 6e5), "{value:?}");
        }
        other => panic!("expected BadVector, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("layout_outside_box.ron") && msg.contains("±1e6 m"),
        "{msg}"
    );
}

#[test]
fn a_jitter_beyond_the_box_is_refused_at_the_jitter() {
    let (field, line, _) = refused_at("huge_jitter.ron");
    assert_eq!(
        (field.as_str(), line),
        ("pieces[0].perturb.vertical.Uniform.max", 5)
    );
}

#[test]
fn a_jitter_that_moves_a_sphere_beyond_the_box_names_the_piece_and_sphere() {
    let (field, _, _) = refused_at("huge_overflow.ron");
    assert_eq!(field, "pieces[0].kind.Spheres.spheres[0].centre");
    let e = try_load("jitter_outside_box.ron").expect_err("some z > 1e6 m");
    assert!(
        matches!(e.root(), BedError::BadVector { field, value, .. }
            if field.starts_with("pieces[0].sphere[") && value[2] > 1e6),
        "{e:?}"
    );
}

// ---- 2. The placed grain against the walls ----

#[test]
fn a_grain_in_a_wall_is_refused_with_the_wall_and_depth() {
    let e = try_load("grain_in_wall.ron").expect_err("the grain's top is inside the slab");
    match e.root() {
        BedError::GrainInWall {
            link: None,
            wall: 0,
            depth,
            ..
        } => {
            // Rest height d√(2/3) for equal spheres; depth = r − (underside − rest height).
            // 1e-15 m: a few ulps of ~1e-3 m quantities (trilateration plus parry's projection).
            let want = 0.004 - (0.008 - 0.008 * (2.0f64 / 3.0).sqrt());
            assert!((depth - want).abs() < 1e-15, "{depth} vs {want}");
        }
        other => panic!("expected GrainInWall for the start pocket, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("walls[0]") && msg.contains("start pocket") && msg.contains("grain_in_wall"),
        "{msg}"
    );
}

#[test]
fn the_chain_stops_before_a_wall_and_a_needed_link_in_a_wall_is_refused() {
    let e = try_load("wall_downstream.ron").expect_err("20 pockets run under the slab");
    let k = match e.root() {
        BedError::GrainInWall {
            link: Some(k),
            wall: 0,
            depth,
            ..
        } => {
            assert!(*depth > 0.0);
            *k
        }
        other => panic!("expected GrainInWall for a chain link, got {other:?}"),
    };
    assert!(e.to_string().contains("pockets_downstream"), "{e}");
    // Asking for fewer pockets: the chain ends before the first pocket under the slab, and every
    // link left is clear of it.
    let text = std::fs::read_to_string(data("wall_downstream.ron")).unwrap();
    let text = text.replace("pockets_downstream: 20", "pockets_downstream: 1");
    let bed = entrain_bed::from_ron(&text, "wall_downstream.ron", &data("")).unwrap();
    let placed = bed.placement.as_ref().unwrap();
    assert_eq!(
        placed.chain.len(),
        k,
        "the chain must end at the first blocked link"
    );
    // The same bed without the slab has a longer chain, of which ours is the start.
    let mut spec = entrain_bed::BedSpec::from_ron(&text, "wall_downstream.ron").unwrap();
    spec.walls.clear();
    let open = spec.build().unwrap();
    let open_chain = &open.placement.as_ref().unwrap().chain;
    assert!(open_chain.len() > k, "{} <= {k}", open_chain.len());
    assert_eq!(&open_chain[..k], &placed.chain[..]);
    // The first dropped link is the one under the slab: grain top above its underside (8 mm)
    // or its side (y = 55 mm) within a grain radius.
    let dropped = open_chain[k].rest;
    assert!(dropped.y + 0.004 > 0.055, "{dropped:?}");
}

// ---- 3. The default placement on the paper's bed ----

/// The default placement (`Central`, `PerpendicularToEdge(near_deg: 90.0)`) on an n × n layer of
/// 8 mm spheres, checked against a brute force over every pocket.
fn default_placement_on(n: u32) -> (usize, bool) {
    use entrain_bed::{BedSpec, Downstream, PocketChoice};
    let text = format!(
        "(pieces: [(kind: HexLayer(nx: {n}, ny: {n}, diameter: 0.008))], placement: Some((grain_diameter: 0.008)))"
    );
    let spec = BedSpec::from_ron(&text, "default.ron").unwrap();
    let bed = spec.build().unwrap_or_else(|e| panic!("{n} × {n}: {e}"));
    let placed = bed.placement.as_ref().unwrap();
    assert!(matches!(placed.downstream, Downstream::Edge { .. }));
    // Equal spheres, regular pocket: tan θ0 = 2√2; 1e-12 relative is the crate's tangency bar
    // (trilateration in closed form, rounding ~1e-15).
    assert!((placed.pivot_angle().tan() / 8f64.sqrt() - 1.0).abs() < 1e-12);
    // Brute force: every pocket strictly nearer the centre of the rest box than the chosen one
    // has an ambiguous flow.
    let rests: Vec<_> = bed.pockets.iter().map(|p| p.rest.truncate()).collect();
    let lo = rests.iter().fold(rests[0], |a, &b| a.min(b));
    let hi = rests.iter().fold(rests[0], |a, &b| a.max(b));
    let centre = 0.5 * lo + 0.5 * hi;
    let dist = |i: usize| (rests[i] - centre).length_squared();
    let chosen = placed.pocket_index;
    let mut ambiguous_nearer = false;
    for i in 0..bed.pockets.len() {
        let mut s = spec.placement.clone().unwrap();
        s.pocket = PocketChoice::Index(i);
        let r = bed.place(&s);
        if dist(i) < dist(chosen) {
            assert!(
                matches!(r, Err(BedError::AmbiguousFlow { .. })),
                "pocket {i} is nearer and unambiguous"
            );
            ambiguous_nearer = true;
        } else if i == chosen {
            assert!(r.is_ok());
        }
    }
    (chosen, ambiguous_nearer)
}

#[test]
fn central_takes_the_most_central_pocket_with_an_unambiguous_flow() {
    // 16 × 16: the most central pocket is PlusY, on which the default flow ties: the review's
    // AmbiguousFlow. Now the nearest MinusY pocket is taken.
    let (_, skipped) = default_placement_on(16);
    assert!(
        skipped,
        "16 × 16 should have an ambiguous pocket nearer the centre"
    );
    default_placement_on(15);
}

// ---- 4. A size typo is an error, not an attempt to allocate ----

#[test]
fn a_size_typo_is_refused_naming_the_field_and_the_cap() {
    // Refused by counting, before any allocation: the test would abort (or take minutes) if the
    // 3.6e9-sphere layer were allocated.
    let e = try_load("size_typo.ron").expect_err("3.6e9 spheres");
    match e.root() {
        BedError::TooMany {
            field, count, max, ..
        } => {
            assert_eq!(field, "pieces[0].kind.HexLayer (nx × ny × layers)");
            assert_eq!(*count, 3_600_000_000);
            assert_eq!(*max, entrain_bed::MAX_SPHERES as u128);
            assert_eq!(*max, 200_000_000);
        }
        other => panic!("expected TooMany, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("HexLayer") && msg.contains("200000000"),
        "{msg}"
    );

    let e = try_load("too_many_together.ron").expect_err("3e8 spheres in two pieces");
    assert!(
        matches!(e.root(), BedError::TooMany { field, count: 300_000_000, .. } if field.starts_with("pieces[1]")),
        "{e:?}"
    );
}

// ---- 5. Pockets on four co-circular supports ----

#[test]
fn a_square_bed_has_pockets_on_four_supports() {
    let bed = try_load("square.ron").unwrap_or_else(|e| panic!("{e}"));
    let d = 0.01;
    // Four squares, one pocket each (the four triples of a square are one resting place).
    assert_eq!(bed.pockets.len(), 4, "{:#?}", bed.pockets);
    for p in &bed.pockets {
        // Centre above the square's centre at height d/√2 (|P − Bᵢ| = d to each corner at
        // horizontal distance d/√2). 1e-12 relative: the crate's tangency bar (closed-form
        // trilateration of centimetre values rounds at ~1e-17 m).
        let corners: Vec<usize> = (0..9)
            .filter(|&i| (bed.fixed.centres()[i] - p.rest).length() < 1.5 * d)
            .collect();
        assert_eq!(corners.len(), 4, "pocket {p:?}");
        for &i in &corners {
            let gap = (bed.fixed.centres()[i] - p.rest).length() - d;
            assert!(gap.abs() < 1e-12 * d, "not tangent to sphere {i}: {gap:e}");
        }
        assert!(
            (p.rest.z / (d / 2f64.sqrt()) - 1.0).abs() < 1e-12,
            "{}",
            p.rest.z
        );
        // The three supports listed are three of the four corners: a right isosceles triangle
        // (all four triangles of a square are equally well conditioned; the first is kept).
        assert!(p.supports.iter().all(|s| corners.contains(s)), "{p:?}");
        assert_eq!(p.supports, [corners[0], corners[1], corners[2]]);
    }
    // Pushed towards −y across the square's outer edge: the pivot is that edge, at horizontal
    // distance d/2 from the centre and depth d/√2 below it: tan θ0 = √2 (1e-12 as above).
    let placed = bed.placement.as_ref().unwrap();
    assert!(matches!(
        placed.downstream,
        entrain_bed::Downstream::Edge { .. }
    ));
    let tan = placed.pivot_angle().tan();
    assert!((tan / 2f64.sqrt() - 1.0).abs() < 1e-12, "{tan}");
    assert!((placed.pivot_radius() / (d * (0.75f64).sqrt()) - 1.0).abs() < 1e-12);
    // Any triple of the four gives the same resting centre.
    let p0 = bed.rest_position([0, 1, 3], d).unwrap();
    let p1 = bed.rest_position([1, 3, 4], d).unwrap();
    assert!((p0 - p1).length() < 1e-15, "{p0} vs {p1}");
}

#[test]
fn a_flow_through_the_inner_edge_of_a_square_pocket_is_refused() {
    // The default flow (perpendicular to the edge nearest +y) picks the triangle's hypotenuse,
    // which the grain sits on: refused with a message, never a pivot on the diagonal.
    let text = std::fs::read_to_string(data("square.ron")).unwrap();
    let text = text.replace(", flow: Angle(deg: 270.0)", "");
    let e = entrain_bed::from_ron(&text, "square.ron", &data("")).unwrap_err();
    assert!(
        matches!(e.root(), BedError::Invalid { field, message } if field == "placement.flow" && message.contains("more than three supports")),
        "{e:?}"
    );
}

// ---- 7. Messages, CSV headers, material names ----

#[test]
fn tiny_numbers_print_short_in_messages() {
    let e = try_load("tiny_diameter.ron").expect_err("a negative diameter");
    let msg = e.to_string();
    assert!(msg.contains("= -1e-320"), "{msg}");
    assert!(msg.len() < 200, "{} characters: {msg}", msg.len());
}

#[test]
fn a_typo_in_the_first_csv_line_is_a_bad_number_not_a_bad_header() {
    let e = try_load("csv_typo_first_line.ron").expect_err("0.0o1 is not a number");
    match e.root() {
        BedError::Csv {
            line,
            column,
            name,
            message,
            ..
        } => {
            assert_eq!((*line, *column, *name), (1, 1, "x"));
            assert!(message.contains("\"0.0o1\" is not a number"), "{message}");
        }
        other => panic!("expected a CSV error, got {other:?}"),
    }
    // A real header (any case) is still accepted.
    let spheres =
        entrain_bed::csv::parse_spheres("X,Y,Z,Diameter\n0.0,0.0,0.0,0.008\n", "h.csv").unwrap();
    assert_eq!(spheres.len(), 1);
}

#[test]
fn material_names_that_would_break_the_csv_are_refused() {
    let e = try_load("bad_material.ron").expect_err("a comma in a material name");
    assert!(
        matches!(e.root(), BedError::Invalid { field, .. } if field == "walls[0].HalfSpace.material"),
        "{e:?}"
    );
    for bad in ["a\"b", "line\nbreak", ""] {
        let text = format!(
            "(pieces: [(kind: HexLayer(nx: 2, ny: 2, diameter: 0.008), material: {bad:?})])"
        );
        let e = entrain_bed::from_ron(&text, "m.ron", &data("")).unwrap_err();
        assert!(
            matches!(e.root(), BedError::Invalid { field, .. } if field == "pieces[0].material"),
            "{bad:?}: {e:?}"
        );
    }
}
