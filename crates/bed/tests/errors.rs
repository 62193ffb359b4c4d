//! Every documented refusal, each produced by a bad file under `tests/data/`: the error names
//! the file, the field (or sphere, or pocket) and, for syntax, the line and column.

mod common;

use common::data;
use entrain_bed::{BedError, load};

/// Loads a bad file and returns the error and its message.
fn fails(name: &str) -> (BedError, String) {
    match load(data(name)) {
        Ok(bed) => panic!(
            "{name} should be refused, built {} spheres",
            bed.fixed.len()
        ),
        Err(e) => {
            let msg = e.to_string();
            (e, msg)
        }
    }
}

/// The message names the file.
fn in_file(msg: &str, name: &str) {
    assert!(msg.contains(name), "message does not name {name}: {msg}");
}

#[test]
fn syntax_errors_give_file_line_column_and_field() {
    for (name, line, column_at_least, needle) in [
        ("unknown_field.ron", 3, 30, "diamter"),
        ("missing_field.ron", 3, 20, "ny"),
        ("missing_comma.ron", 3, 20, "Expected comma"),
        ("wrong_type.ron", 3, 40, "expected a number, found \"8 mm\""),
        // Issue 17: these read "Expected comma" and "Expected option" alone.
        ("float_count.ron", 3, 34, "expected an integer, found 16.0"),
        (
            "bare_option.ron",
            4,
            58,
            "expected `Some(MinusY)` or `None`: this field is optional",
        ),
    ] {
        let (e, msg) = fails(name);
        match e {
            BedError::Syntax {
                file,
                line: l,
                column,
                message,
            } => {
                assert!(file.ends_with(name));
                assert_eq!(l, line, "{name}: {msg}");
                assert!(column >= column_at_least, "{name}: {msg}");
                assert!(message.contains(needle), "{name}: {msg}");
            }
            other => panic!("{name}: expected a syntax error, got {other:?}"),
        }
        in_file(&msg, &format!("{name}:{line}:"));
    }
}

#[test]
fn out_of_range_numbers_name_the_field_and_range() {
    for (name, field) in [
        ("negative_diameter.ron", "pieces[0].kind.HexLayer.diameter"),
        ("gap_too_large.ron", "pieces[0].kind.HexLayer.gap"),
        ("zero_nx.ron", "pieces[0].kind.HexLayer.nx"),
        (
            "bad_truncation.ron",
            "pieces[0].perturb.diameter.Uniform.max",
        ),
        ("bad_grain.ron", "placement.grain_diameter"),
    ] {
        let (e, msg) = fails(name);
        match e.root() {
            BedError::OutOfRange {
                field: f, valid, ..
            } => {
                assert_eq!(f, field, "{msg}");
                assert!(!valid.is_empty());
            }
            other => panic!("{name}: expected OutOfRange, got {other:?}"),
        }
        in_file(&msg, name);
        assert!(msg.contains(field) && msg.contains("must be"), "{msg}");
    }
}

#[test]
fn bad_vectors_and_inconsistent_values_name_the_field() {
    for (name, field) in [
        ("zero_normal.ron", "walls[0].HalfSpace.normal"),
        ("inverted_box.ron", "pieces[0].keep.Union[0].Box.max"),
    ] {
        let (e, msg) = fails(name);
        assert!(
            matches!(e.root(), BedError::BadVector { field: f, .. } if f == field),
            "{name}: {e:?}"
        );
        in_file(&msg, name);
    }
    for (name, field) in [
        ("empty_union.ron", "pieces[0].cut.Union"),
        ("mesh_index.ron", "walls[0].TriMesh.triangles[0]"),
        (
            "nominal_outside_truncation.ron",
            "pieces[0].perturb.diameter.Normal",
        ),
    ] {
        let (e, msg) = fails(name);
        assert!(
            matches!(e.root(), BedError::Invalid { field: f, .. } if f == field),
            "{name}: {e:?}"
        );
        in_file(&msg, name);
    }
}

#[test]
fn csv_errors_give_file_line_and_column() {
    for (name, csv, line, column) in [
        ("csv_bad_number.ron", "bad_number.csv", 3, 2),
        ("csv_missing_column.ron", "missing_column.csv", 2, 4),
        ("csv_bad_header.ron", "bad_header.csv", 1, 3),
        ("csv_bad_diameter.ron", "bad_diameter.csv", 2, 4),
    ] {
        let (e, msg) = fails(name);
        match e.root() {
            BedError::Csv {
                file,
                line: l,
                column: c,
                ..
            } => {
                assert!(file.ends_with(csv), "{msg}");
                assert_eq!((*l, *c), (line, column), "{msg}");
            }
            other => panic!("{name}: expected a CSV error, got {other:?}"),
        }
        in_file(&msg, &format!("{csv}:{line}"));
    }
    let (e, msg) = fails("csv_missing_file.ron");
    assert!(matches!(e.root(), BedError::Io { .. }), "{e:?}");
    in_file(&msg, "no_such_file.csv");
    let (e, _) = match load(data("does_not_exist.ron")) {
        Err(e) => (e.clone(), e.to_string()),
        Ok(_) => panic!("a missing file loads"),
    };
    assert!(matches!(e, BedError::Io { .. }));
}

#[test]
fn overlapping_spheres_are_reported_with_the_pair_and_amount() {
    let (e, msg) = fails("overlap.ron");
    match e.root() {
        BedError::Overlap {
            a,
            b,
            overlap,
            others,
            ..
        } => {
            // Sphere (0.004, 0, 0) of diameter 4 mm against the layer's spheres at x = 0 and
            // x = 8 mm: centre distance 4 mm, radii sum 6 mm, overlap 2 mm (equal for both).
            assert_eq!((a.mobile, a.piece), (false, 0));
            assert_eq!((b.mobile, b.index, b.piece), (false, 16, 1));
            assert!((overlap - 0.002).abs() < 1e-15, "{overlap}");
            assert_eq!(*others, 1);
        }
        other => panic!("expected Overlap, got {other:?}"),
    }
    in_file(&msg, "overlap.ron");
    assert!(
        msg.contains("pieces[1]") && msg.contains("overlap by 2e-3 m"),
        "{msg}"
    );

    let (e, msg) = fails("through_floor.ron");
    match e.root() {
        BedError::WallOverlap { wall, depth, .. } => {
            assert_eq!(*wall, 0);
            assert!((depth - 0.001).abs() < 1e-15, "{depth}");
        }
        other => panic!("expected WallOverlap, got {other:?}"),
    }
    in_file(&msg, "through_floor.ron");
}

#[test]
fn unsupported_grains_say_why() {
    let (e, _) = fails("all_mobile.ron");
    assert!(matches!(e.root(), BedError::Empty), "{e:?}");
    let (e, _) = fails("falls_through.ron");
    assert!(
        matches!(
            e.root(),
            BedError::FallsThrough {
                supports: [0, 1, 2],
                ..
            }
        ),
        "{e:?}"
    );
    let (e, _) = fails("not_on_three.ron");
    assert!(
        matches!(e.root(), BedError::NotOnAllThree { support: 2, .. }),
        "{e:?}"
    );
    let (e, msg) = fails("blocked.ron");
    match e.root() {
        BedError::Blocked {
            sphere, overlap, ..
        } => {
            assert!(
                sphere.mobile && sphere.index == 0 && sphere.piece == 1,
                "{msg}"
            );
            assert!((overlap - 0.008).abs() < 1e-12, "{overlap}");
        }
        other => panic!("expected Blocked, got {other:?}"),
    }
    let (e, _) = fails("collinear.ron");
    assert!(matches!(e.root(), BedError::Degenerate { .. }), "{e:?}");
    let (e, msg) = fails("no_pocket.ron");
    assert!(
        matches!(e.root(), BedError::NoPocket { falls_through, .. } if *falls_through > 0),
        "{e:?}"
    );
    in_file(&msg, "no_pocket.ron");
}

#[test]
fn pocket_and_flow_choices_that_cannot_be_met() {
    let (e, msg) = fails("pocket_index.ron");
    assert!(
        matches!(e.root(), BedError::NoSuchPocket { field, .. } if field == "placement.pocket"),
        "{e:?}"
    );
    assert!(msg.contains("18 pockets"), "{msg}");
    let (e, _) = fails("ambiguous_flow.ron");
    assert!(matches!(e.root(), BedError::AmbiguousFlow { .. }), "{e:?}");
    let (e, msg) = fails("too_small.ron");
    match e.root() {
        BedError::BedTooSmall {
            requested,
            available,
            ..
        } => {
            assert_eq!(*requested, 4);
            assert!(*available < 4);
        }
        other => panic!("expected BedTooSmall, got {other:?}"),
    }
    assert!(msg.contains("placement.pockets_downstream"), "{msg}");
    let (e, _) = fails("too_many.ron");
    assert!(matches!(e.root(), BedError::TooMany { .. }), "{e:?}");
}

#[test]
fn a_csv_piece_reads_and_holds_a_grain() {
    let bed = load(data("csv_piece.ron")).unwrap();
    assert_eq!(bed.fixed.len(), 3);
    assert_eq!(bed.materials, ["glass"]);
    assert_eq!(bed.pockets.len(), 1);
    let p = bed.placement.unwrap();
    assert!((p.pivot_angle().tan() - 8f64.sqrt()).abs() < 1e-12);
}

/// Semantic errors point at the line and column of the field they name: the text just before
/// the reported position is `<field name>:` (a defaulted field points at its parent instead).
#[test]
fn semantic_errors_give_the_line_and_column_of_the_field() {
    for name in [
        "negative_diameter.ron",
        "gap_too_large.ron",
        "zero_nx.ron",
        "bad_truncation.ron",
        "bad_grain.ron",
    ] {
        let path = common::data(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let err = entrain_bed::load(&path).unwrap_err();
        let BedError::At { line, column, .. } = &err else {
            panic!("{name}: expected a located error, got {err:?}");
        };
        let field = err.field().unwrap().to_owned();
        let last = field.rsplit('.').next().unwrap();
        let row = text.lines().nth(line - 1).unwrap();
        let before: String = row.chars().take(column - 1).collect();
        assert!(
            before.trim_end().ends_with(&format!("{last}:")),
            "{name}: {line}:{column} in {row:?} for {field}"
        );
        assert!(
            err.to_string().contains(&format!(":{line}:{column}: ")),
            "{err}"
        );
    }
}

/// Pins issue 17, "errors in beds that name the file but no line": an overlap, a sphere in a
/// wall, a bed with no fixed sphere, chosen supports that do not hold the grain, no pocket, an
/// ambiguous flow, a bed too short, a grain in a wall and a missing CSV file were reported as
/// `file: message`. Every file under `tests/data/` that is refused now gives a line: a located
/// error (`At`, at the field, piece, wall or placement field the error comes from), a syntax
/// error, or a CSV error at the CSV file's line.
#[test]
fn every_refused_data_file_gives_a_line() {
    let mut refused = 0;
    let mut names: Vec<_> = std::fs::read_dir(data(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    names.sort();
    for path in names {
        let Err(e) = load(&path) else { continue };
        refused += 1;
        assert!(
            matches!(
                e,
                BedError::At { .. } | BedError::Syntax { .. } | BedError::Csv { .. }
            ),
            "{}: no line: {e}",
            path.display()
        );
    }
    assert!(refused >= 40, "{refused} refused files");
    // Where some of them point: the later piece of an overlap, the wall a sphere is in, the
    // placement's fields, the CSV piece's path (the text at the reported column).
    for (name, line, text) in [
        ("overlap.ron", 4, "(kind: Spheres"),
        ("through_floor.ron", 3, "HalfSpace("),
        ("ambiguous_flow.ron", 6, "PerpendicularToEdge("),
        ("too_small.ron", 8, "4,"),
        ("no_pocket.ron", 3, "0.001"),
        ("csv_missing_file.ron", 1, "\"no_such_file.csv\""),
    ] {
        let e = load(data(name)).map(|_| ()).unwrap_err();
        let BedError::At {
            line: l, column, ..
        } = &e
        else {
            panic!("{name}: {e:?}");
        };
        let src = std::fs::read_to_string(data(name)).unwrap();
        let at: String = src
            .lines()
            .nth(l - 1)
            .unwrap()
            .chars()
            .skip(column - 1)
            .collect();
        assert!(
            *l == line && at.starts_with(text),
            "{name}: {l}:{column} at {at:?}"
        );
    }
    let e = load(data("csv_missing_file.ron")).map(|_| ()).unwrap_err();
    assert!(matches!(e.root(), BedError::Io { .. }), "{e:?}");
    assert_eq!(e.field(), Some("pieces[0].kind.Csv.path"));
}
