//! One description of a pocket: the bed's placement and the rolling-pivot model agree on the
//! pivot angle and radius of the same start pocket, for every shipped bed.

use entrain_bed::load;

fn beds() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/beds");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
}

#[test]
fn placement_and_pivot_model_agree_on_the_start_pocket() {
    let mut checked = 0;
    for path in beds() {
        // A poured bed is made by the DEM, which this crate cannot run: the runner's tests
        // (`every_shipped_scenario_validates`, `tests/poured.rs`) check it.
        let spec = entrain_bed::BedSpec::from_file(&path).unwrap();
        if spec
            .pieces
            .iter()
            .any(|p| matches!(p.kind, entrain_bed::PieceKind::Poured { .. }))
        {
            continue;
        }
        let bed = load(&path).unwrap();
        let Some(placement) = bed.placement.as_ref() else {
            continue;
        };
        let pivot = placement.pivot(7850.0, 9.81).unwrap();
        // Both are closed-form geometry on the same centres: rounding only (1e-12 relative).
        let (a, b) = (placement.pivot_angle(), pivot.theta0);
        assert!(
            ((a - b) / b).abs() < 1e-12,
            "{}: θ0 {a} (bed) vs {b} (pivot)",
            path.display()
        );
        let (r, s) = (placement.pivot_radius(), pivot.path_radius);
        assert!(
            ((r - s) / s).abs() < 1e-12,
            "{}: R {r} vs {s}",
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} beds have a placement");
}
