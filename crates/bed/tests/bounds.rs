//! The bounds that make "the bed builds" mean "the run will start" (issue 17): every position
//! and length within the box of ±1e6 m, sphere diameters within a ratio of each other, the grain
//! within a ratio of the bed's spheres, and searches whose work is counted and refused before
//! they run. Each refusal names the field with its line and column and the valid range, and
//! comes at once — the inputs here ran for minutes or passed and failed later.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{hex_piece, placement, spec};
use entrain_bed::{BedError, Flow, from_ron};

/// Each refusal below must come within this: a hang guard, not a benchmark (they take
/// milliseconds; before the bounds the slowest ran for minutes, or hours). Generous, because the
/// machine running the tests may be busy.
const PROMPT: Duration = Duration::from_secs(10);

/// Builds `text` as the file `name`, timing it; returns the error, which must come within
/// [`PROMPT`].
fn refuse(name: &str, text: &str) -> BedError {
    let t = Instant::now();
    let got = from_ron(text, name, Path::new("."));
    let took = t.elapsed();
    assert!(took < PROMPT, "{name} took {took:?}");
    match got {
        Err(e) => e,
        Ok(bed) => panic!("{name} built {} spheres", bed.fixed.len()),
    }
}

/// The error is located: `file:line:column`, naming `field`; returns the message.
fn located(e: &BedError, name: &str, line: usize, field: &str) -> String {
    let msg = e.to_string();
    match e {
        BedError::At { line: l, .. } => assert_eq!(*l, line, "{msg}"),
        other => panic!("expected a located error, got {other:?}"),
    }
    assert!(msg.starts_with(&format!("{name}:{line}:")), "{msg}");
    assert_eq!(e.field(), Some(field), "{msg}");
    msg
}

/// The paper's bed with `grain_diameter` (written on line 3).
fn paper_with_grain(d: &str) -> String {
    format!(
        "(\n    pieces: [(kind: HexLayer(nx: 16, ny: 16, diameter: 0.008))],\n    placement: Some((grain_diameter: {d}, orientation: Some(MinusY))),\n)\n"
    )
}

/// Pins issue 17, "`check` with `grain_diameter: 4294967296` in a bed's placement runs for
/// minutes; the time grows with the diameter (1e6 takes ~8 s)": the pocket search examined every
/// triple of a bed whose spheres were all within a grain diameter of each other. Both are now
/// refused at the field, in milliseconds.
#[test]
fn a_huge_grain_is_refused_at_once() {
    let e = refuse("huge.ron", &paper_with_grain("4294967296"));
    let msg = located(&e, "huge.ron", 3, "placement.grain_diameter");
    assert!(msg.contains("<= 1e6 m"), "{msg}");
    let e = refuse("big.ron", &paper_with_grain("1e6"));
    let msg = located(&e, "big.ron", 3, "placement.grain_diameter");
    assert!(
        msg.contains("[0.01, 100] × the largest fixed sphere diameter of the bed (0.008 m)")
            && msg.contains("[8e-5, 0.8] m"),
        "{msg}"
    );
}

/// Pins issue 17, "`grain_diameter: 8` (unit mistake: 'went unstable … overlap')": a grain in
/// millimetres is refused at load, and the message says which number was meant.
#[test]
fn a_grain_in_millimetres_is_refused_with_the_unit() {
    let e = refuse("mm.ron", &paper_with_grain("8"));
    let msg = located(&e, "mm.ron", 3, "placement.grain_diameter");
    assert!(
        msg.contains("lengths are in metres: if 8.0 is in mm, write 0.008"),
        "{msg}"
    );
    // A bed written in millimetres under a grain in metres is told so the other way round.
    let text = paper_with_grain("0.008").replace("diameter: 0.008))", "diameter: 8.0))");
    let e = refuse("bed_mm.ron", &text);
    let msg = located(&e, "bed_mm.ron", 3, "placement.grain_diameter");
    assert!(msg.contains("written in millimetres?"), "{msg}");
    // Within the ratio, the grain is placed (ratio 100 on the paper's bed: every triple examined,
    // a few seconds, the work counted well within its limit).
    for d in ["0.0024", "0.08"] {
        let bed = from_ron(&paper_with_grain(d), "ok.ron", Path::new(".")).unwrap();
        assert!(bed.placement.is_some(), "{d}");
    }
}

/// A grain 10 times the spheres of a 100 × 100 layer is within the ratio, but its pocket search
/// visits ~2 × 10¹¹ spheres (161 s measured before the limit): refused by counting, at once.
#[test]
fn a_pocket_search_beyond_its_work_limit_is_refused_before_it_runs() {
    let t = Instant::now();
    let e = spec(
        vec![hex_piece(100, 100, 0.008, 0.0)],
        Some(placement(0.08, None, Flow::default(), 0)),
    )
    .build()
    .map(|_| ())
    .unwrap_err();
    assert!(t.elapsed() < PROMPT, "{:?}", t.elapsed());
    match &e {
        BedError::TooMany {
            field, count, max, ..
        } => {
            assert_eq!(field, "placement.grain_diameter");
            assert_eq!(*max, entrain_bed::MAX_POCKET_VISITS);
            assert!(*count > 10 * max, "{e}");
        }
        other => panic!("expected TooMany, got {other:?}"),
    }
}

/// Pins issue 17, "a wall centred at x = 1e308" passing `check` and failing later: every
/// position and length is within ±1e6 m, refused at its field with line and column.
#[test]
fn positions_and_lengths_beyond_the_box_are_refused_at_their_field() {
    let layer = "(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008))";
    let cases = [
        (
            format!("(\n pieces: [{layer}],\n walls: [Cuboid(centre: (1e308, 0.0, 0.0), half_extents: (1.0, 1.0, 1.0))],\n)"),
            "walls[0].Cuboid.centre",
        ),
        (
            format!("(\n pieces: [{layer}],\n walls: [Cuboid(centre: (0.0, 0.0, -2.0), half_extents: (2e6, 1.0, 1.0))],\n)"),
            "walls[0].Cuboid.half_extents",
        ),
        (
            format!("(\n pieces: [{layer}],\n walls: [HalfSpace(point: (0.0, 0.0, -1e7), normal: (0.0, 0.0, 1.0))],\n)"),
            "walls[0].HalfSpace.point",
        ),
        (
            format!("(\n pieces: [{layer}],\n walls: [TriMesh(vertices: [(0.0, 0.0, -1.0), (1.0, 0.0, -1.0), (0.0, 1e9, -1.0)], triangles: [(0, 1, 2)])],\n)"),
            "walls[0].TriMesh.vertices[2]",
        ),
        (
            "(\n pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008,\n origin: (0.0, -3e6, 0.0)))],\n)".to_owned(),
            "pieces[0].kind.HexLayer.origin",
        ),
        (
            "(\n pieces: [(kind: Spheres(spheres: [\n (centre: (0.0, 0.0, 0.0), diameter: 2e6)]))],\n)".to_owned(),
            "pieces[0].kind.Spheres.spheres[0].diameter",
        ),
        (
            "(\n pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008),\n keep: Some(Box(min: (-1e9, -1.0, -1.0), max: (1.0, 1.0, 1.0))))],\n)".to_owned(),
            "pieces[0].keep.Box.min",
        ),
        (
            "(\n pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008),\n cut: Some(Cylinder(base: (0.0, 0.0, 0.0), axis: (0.0, 0.0, 1.0), radius: 1e300, length: 1.0)))],\n)".to_owned(),
            "pieces[0].cut.Cylinder.radius",
        ),
        (
            "(\n pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008),\n perturb: Some((seed: 1, horizontal: Some(Normal(std: 1e7, max: 1.0)))))],\n)".to_owned(),
            "pieces[0].perturb.horizontal.Normal.std",
        ),
        (
            format!("(\n pieces: [{layer}],\n placement: Some((grain_diameter: 0.008,\n pocket: Nearest((1e300, 0.0, 0.0)))),\n)"),
            "placement.pocket.Nearest",
        ),
    ];
    for (text, field) in cases {
        let e = refuse("box.ron", &text);
        let line = text
            .lines()
            .position(|l| l.contains(field.rsplit('.').next().unwrap().split('[').next().unwrap()))
            .unwrap()
            + 1;
        let msg = located(&e, "box.ron", line, field);
        assert!(msg.contains("1e6 m"), "{msg}");
    }
}

/// Sphere diameters within [`entrain_bed::MAX_DIAMETER_RATIO`] of each other: one sphere 1000
/// times the layer's (metres for millimetres) is refused at its diameter, naming the smallest;
/// 100 times is accepted. Before, it was built with every small sphere's overlap search scanning
/// the big one's cells (190 s for a 10⁶-sphere layer at ratio 100).
#[test]
fn diameters_far_apart_are_refused_naming_both() {
    let text = |d: &str| {
        format!(
            "(\n pieces: [\n (kind: HexLayer(nx: 4, ny: 4, diameter: 0.008)),\n (kind: Spheres(spheres: [(centre: (-10.0, 0.0, 0.0), diameter: {d})])),\n ],\n)"
        )
    };
    let e = refuse("sizes.ron", &text("8.0"));
    let msg = located(
        &e,
        "sizes.ron",
        4,
        "pieces[1].kind.Spheres.spheres[0].diameter",
    );
    assert!(
        msg.contains("<= 100 × the smallest sphere diameter of the bed (0.008 m at pieces[0].kind.HexLayer.diameter) = 0.8 m")
            && msg.contains("if 8.0 is in mm, write 0.008"),
        "{msg}"
    );
    assert!(from_ron(&text("0.8"), "ok.ron", Path::new(".")).is_ok());
    // A perturbation's range counts as the diameters it can draw.
    let e = refuse(
        "range.ron",
        "(\n pieces: [(kind: HexLayer(nx: 4, ny: 4, diameter: 0.008),\n perturb: Some((seed: 3, diameter: Some(Uniform(min: 0.00001, max: 0.008)))))],\n)",
    );
    located(&e, "range.ron", 3, "pieces[0].perturb.diameter.Uniform.max");
}

/// A dense layer and one sphere far away (inside the box): the overlap grid, at most 2n + 64
/// cells over the whole extent, puts ~6 × 10⁴ spheres in a cell, and the check would visit
/// ~5 × 10¹¹ (hours). Counted first, refused naming `pieces`.
#[test]
fn an_overlap_check_beyond_its_work_limit_is_refused_before_it_runs() {
    let mut s = spec(vec![hex_piece(1000, 1000, 0.008, 0.0)], None);
    let mut far = hex_piece(1, 1, 0.008, 0.0);
    if let entrain_bed::PieceKind::HexLayer { origin, .. } = &mut far.kind {
        origin.x = 1e6;
    }
    s.pieces.push(far);
    let t = Instant::now();
    let e = s.build().map(|_| ()).unwrap_err();
    assert!(t.elapsed() < PROMPT, "{:?}", t.elapsed());
    assert!(
        matches!(&e, BedError::TooMany { field, count, max, .. }
            if field == "pieces" && *max == entrain_bed::MAX_OVERLAP_VISITS && count > max),
        "{e:?}"
    );
    assert!(e.to_string().contains("overlap check"), "{e}");
}

/// CSV numbers are bounded by the box too, reported at the CSV file's line and column.
#[test]
fn csv_numbers_beyond_the_box_give_the_csv_line() {
    let e =
        entrain_bed::csv::parse_spheres("x,y,z,diameter\n0,0,0,0.008\n0,2e6,0,0.008\n", "far.csv")
            .unwrap_err();
    assert!(
        matches!(
            &e,
            BedError::Csv {
                line: 3,
                column: 2,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("within ±1e6 m"), "{e}");
}

/// A triangle mesh wall is capped at [`entrain_bed::MAX_WALL_TRIANGLES`] triangles: parry3d's
/// index over them cannot be reserved fallibly.
#[test]
fn a_mesh_beyond_its_cap_is_refused() {
    let n = entrain_bed::MAX_WALL_TRIANGLES + 1;
    let mut tris = String::with_capacity(12 * n);
    for _ in 0..n {
        tris.push_str("(0, 1, 2),");
    }
    let text = format!(
        "(\n pieces: [(kind: HexLayer(nx: 2, ny: 2, diameter: 0.008))],\n walls: [TriMesh(vertices: [(0.0, 0.0, -1.0), (1.0, 0.0, -1.0), (0.0, 1.0, -1.0)],\n triangles: [{tris}])],\n)"
    );
    let e = refuse("mesh.ron", &text);
    assert!(
        matches!(e.root(), BedError::TooMany { field, count, .. }
            if field == "walls[0].TriMesh.triangles" && *count == n as u128),
        "{e:?}"
    );
    located(&e, "mesh.ron", 4, "walls[0].TriMesh.triangles");
}
