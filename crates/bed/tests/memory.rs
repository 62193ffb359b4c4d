//! Memory the machine cannot give is an `OutOfMemory` error naming the field, never an abort.
//!
//! Each case builds a bed below the sphere caps in a child process whose address space is
//! limited (`sh -c 'ulimit -v …; exec <this test binary> --exact <case> --ignored'`), so the
//! allocation that does not fit fails there, whatever the machine running the tests has. The
//! child cases are `#[ignore]`d: run on their own, without the limit, they would just build.

mod common;

use common::{hex_piece, placement, spec};
use entrain_bed::{BedError, Flow};

/// The child's address space (kB). The test binary and its thread take ~20–30 MB of it
/// (measured: 3500 × 3500 spheres, 416 MB, fit under 450 MB); the beds below leave ≥ 75 MB of
/// margin on either side of the allocation that must fail.
#[cfg(unix)]
const LIMIT_KB: u64 = 512 * 1024;

/// Runs the ignored test `case` of this binary in a child limited to [`LIMIT_KB`] and asserts that
/// it passed: exit status 0, not killed by a signal (an abort is SIGABRT).
#[cfg(unix)]
fn run_limited(case: &str) {
    use std::os::unix::process::ExitStatusExt;
    let exe = std::env::current_exe().expect("the test binary's path");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -v "$1" && exec "$2" --exact "$3" --ignored --test-threads=1"#)
        .arg("sh")
        .arg(LIMIT_KB.to_string())
        .arg(&exe)
        .arg(case)
        .output()
        .expect("sh runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        out.status.signal(),
        None,
        "{case} was killed by a signal (6 is an abort):\n{text}"
    );
    assert!(out.status.success(), "{case} failed:\n{text}");
    assert!(text.contains("1 passed"), "{case} did not run:\n{text}");
}

/// Pins issue 17, "a HexLayer just under the documented size cap aborts with SIGABRT under an
/// 8 GB address-space limit": the spheres were reserved fallibly, but the overlap check's grid
/// (16 bytes a sphere) was not. 3500 × 3500 spheres hold 416 MB, which fits in 512 MB; their
/// grid, 196 MB more, does not.
#[test]
#[cfg(unix)]
fn the_overlap_grid_that_does_not_fit_is_an_error_not_an_abort() {
    run_limited("child_overlap_grid_out_of_memory");
}

/// The child of [`the_overlap_grid_that_does_not_fit_is_an_error_not_an_abort`].
#[test]
#[ignore = "run in a child process with a limited address space by the test above"]
fn child_overlap_grid_out_of_memory() {
    // Not `expect_err`: it would format the whole bed.
    let Err(e) = spec(vec![hex_piece(3500, 3500, 0.008, 0.0)], None).build() else {
        panic!("the overlap grid fits: raise the bed or lower the limit");
    };
    match e.root() {
        BedError::OutOfMemory { field, bytes, .. } => {
            assert_eq!(field, "pieces");
            // 4 bytes a sphere twice and 4 a cell (at most 2n + 64 cells, + 1 end).
            let n = 3500 * 3500;
            assert!((16 * n..=16 * n + 260).contains(bytes), "{e}");
        }
        other => panic!("expected OutOfMemory, got {other:?}"),
    }
}

/// Pins the same bug in the pocket search: the pocket list (two 152-byte pockets a sphere) grew
/// by `push`, which aborts. 2000 × 2000 spheres and their grids fit; their 8 × 10⁶ pockets do not.
#[test]
#[cfg(unix)]
fn pockets_that_do_not_fit_are_an_error_not_an_abort() {
    run_limited("child_pockets_out_of_memory");
}

/// The child of [`pockets_that_do_not_fit_are_an_error_not_an_abort`].
#[test]
#[ignore = "run in a child process with a limited address space by the test above"]
fn child_pockets_out_of_memory() {
    let Err(e) = spec(
        vec![hex_piece(2000, 2000, 0.008, 0.0)],
        Some(placement(0.008, None, Flow::default(), 0)),
    )
    .build() else {
        panic!("the pockets fit: raise the bed or lower the limit");
    };
    assert!(
        matches!(e.root(), BedError::OutOfMemory { field, .. } if field == "placement.grain_diameter"),
        "{e:?}"
    );
    assert!(e.to_string().contains("pockets"), "{e}");
}

/// A bed with a placement is capped at `MAX_PLACED_SPHERES` (10⁷), by counting before anything
/// is allocated: its pocket search needs ~400 bytes a sphere, so the bed cap of 2 × 10⁸ would
/// need ~80 GB. 4000 × 4000 = 1.6 × 10⁷ spheres, fine without a placement, is refused with one.
#[test]
fn a_bed_with_a_placement_has_a_lower_cap() {
    let layer = || vec![hex_piece(4000, 4000, 0.008, 0.0)];
    let e = spec(layer(), Some(placement(0.008, None, Flow::default(), 0)))
        .build()
        .map(|_| ())
        .unwrap_err();
    match e.root() {
        BedError::TooMany {
            field, count, max, ..
        } => {
            assert_eq!(field, "pieces[0].kind.HexLayer (nx × ny × layers)");
            assert_eq!((*count, *max), (16_000_000, 10_000_000));
            assert_eq!(*max, entrain_bed::MAX_PLACED_SPHERES as u128);
        }
        other => panic!("expected TooMany, got {other:?}"),
    }
    assert!(e.to_string().contains("with a placement"), "{e}");
    // Without a placement the same layer is below the cap (the build is not run: 0.8 GB).
    const { assert!(16_000_000 < entrain_bed::MAX_SPHERES) };
}
