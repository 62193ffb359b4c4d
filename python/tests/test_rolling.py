"""The rolling model from Python: analytic values, vectorised = scalar, the runner's rows."""

import math

import numpy as np
import pytest

import entrain

from conftest import SCENARIOS

D = 0.008


@pytest.fixture(scope="module")
def pivot():
    return entrain.Pivot.tetrahedral(D, D)


def test_the_papers_pocket(pivot):
    # Equal spheres in a tetrahedral pocket, flow across an edge: tan θ0 = 2√2, and the grain
    # rolls about the line through the two downstream supports' centres, which with the
    # grain's centre make an equilateral triangle of side d: R = d √3/2.
    assert math.tan(pivot.theta0) == pytest.approx(2 * math.sqrt(2), rel=1e-12)
    r_edge = D * math.sqrt(3) / 2
    assert pivot.path_radius == pytest.approx(r_edge, rel=1e-12)
    assert pivot.static_threshold == pytest.approx(1 / math.tan(pivot.theta0), rel=1e-12)
    assert pivot.t_ff == pytest.approx(math.sqrt(2 * D / 9.81), rel=1e-12)
    assert sorted(pivot.pivoting) == [1, 2]


def test_a_pocket_from_sphere_positions_is_the_tetrahedral_one(pivot):
    c = D / math.sqrt(3)
    supports = [[-c, 0, 0], [0.5 * c, 0.5 * D, 0], [0.5 * c, -0.5 * D, 0]]
    grain = [0.0, 0.0, D * math.sqrt(2.0 / 3.0)]
    p = entrain.Pivot.from_spheres(grain, D / 2, supports, [D / 2] * 3)
    assert p.theta0 == pytest.approx(pivot.theta0, rel=1e-12)
    assert p.modified_mass == pytest.approx(pivot.modified_mass, rel=1e-12)
    # Many at once, one of them lifted off its supports: reported, not dropped.
    n = 5
    g = np.tile(grain, (n, 1))
    g[3, 2] += 1e-4
    out = entrain.pockets(g, np.full(n, D / 2), np.tile(supports, (n, 1, 1)), np.full((n, 3), D / 2))
    assert out["valid"].tolist() == [True, True, True, False, True]
    assert "does not rest on support" in out["reason"][3]
    assert np.isnan(out["theta0"][3])
    np.testing.assert_allclose(out["theta0"][out["valid"]], pivot.theta0, rtol=1e-12)
    assert sorted(out["pivot"][0].tolist()) == [1, 2]
    with pytest.raises(entrain.ParameterError):
        entrain.pockets(g, np.full(n, D / 2), np.tile(supports, (n, 1, 1)), np.full((n, 2), D / 2))


def test_vectorised_equals_scalar(pivot):
    f = np.linspace(0.5, 20.0, 25)
    t = pivot.critical_duration(f, 1.0)
    assert t.shape == f.shape
    for fi, ti in zip(f, t):
        assert pivot.critical_duration(float(fi), 1.0) == ti  # the same code: bit for bit
    # Any shape in, that shape out; a scalar gives a float.
    grid = f.reshape(5, 5)
    assert pivot.critical_duration(grid, 1.0).shape == (5, 5)
    assert isinstance(pivot.closed_duration(2.0, 0.27), float)
    # Threads change nothing.
    np.testing.assert_array_equal(pivot.critical_duration(f, 1.0, threads=2), t)


def test_exact_thresholds_invert(pivot):
    f = np.array([0.6, 1.0, 2.0, 5.0, 15.0])
    for lam in (0.27, 1.0):
        t = pivot.critical_duration(f, lam)
        # λ reached at the critical duration is λ (the search's rtol 1e-9 on T moves λ by
        # about as much, times dλ/dT·T/λ ≤ ~10 here).
        np.testing.assert_allclose(pivot.mobility(f, t), lam, rtol=1e-7)
        np.testing.assert_allclose(pivot.critical_force(t, lam), f, rtol=1e-7)
        # The closed form (Eq. 5) and its inverse.
        tc = pivot.closed_duration(f, lam)
        np.testing.assert_allclose(pivot.closed_force(tc, lam), f, rtol=1e-10)
        np.testing.assert_allclose(pivot.closed_mobility(f, tc), lam, rtol=1e-10)


def test_the_exact_model_matches_the_runners_rows(tmp_path):
    """Python's vectorised exact thresholds against the runner's own (scalar) rows."""
    results = entrain.run(SCENARIOS / "paper.ron", out=tmp_path / "p", force=True,
                          set=["studies=[Theory((name: \"theory\", lambdas: [0.27, 1.0], "
                               "f_over_w: (0.4, 25.0, 40)))]"])
    pivot = entrain.Pivot.from_scenario(SCENARIOS / "paper.ron")
    rows = results.where(engine="pivot")
    assert rows.rows > 40
    for lam in (0.27, 1.0):
        sel = rows["target"] == f"lambda={lam:g}"
        assert sel.sum() > 10, set(rows["target"])
        t = pivot.critical_duration(rows["f_over_w"][sel], lam)
        # The runner's theory rows are the same model to 1e-9 relative on T.
        np.testing.assert_allclose(t, rows["t_s"][sel], rtol=1e-8)


def test_errors_name_the_element(pivot):
    with pytest.raises(entrain.ParameterError) as e:
        pivot.critical_duration([2.0, 0.1, 3.0], 1.0)
    assert e.value.parameter == "f_over_w" and e.value.index == 1
    assert "static threshold" in str(e.value)
    t = pivot.critical_duration([2.0, 0.1, 3.0], 1.0, errors="nan")
    assert np.isnan(t[1]) and np.isfinite(t[[0, 2]]).all()
    with pytest.raises(entrain.ParameterError):
        pivot.critical_duration(2.0, 1.0, shape="square")
    with pytest.raises(entrain.ParameterError):
        pivot.critical_duration(2.0, 1.0, errors="ignore")
    with pytest.raises(entrain.ParameterError):
        entrain.Pivot.tetrahedral(-1.0, D)


def test_impulse_events_of_a_sine():
    # F = sin t over one period, F_cr = 1/2: one event from π/6 to 5π/6, impulse
    # ∫ sin = cos(π/6) − cos(5π/6) = √3 and peak 1. The record is linear between samples, so
    # the impulse is off by O(h²) ≈ 1e-7 with h = 2π/20000; 1e-6 relative covers it.
    t = np.linspace(0.0, 2 * math.pi, 20001)
    ev = entrain.impulse_events(t, np.sin(t), 0.5)
    assert len(ev["start"]) == 1
    assert ev["start"][0] == pytest.approx(math.pi / 6, rel=1e-6)
    assert ev["duration"][0] == pytest.approx(2 * math.pi / 3, rel=1e-6)
    assert ev["impulse"][0] == pytest.approx(math.sqrt(3), rel=1e-6)
    assert ev["peak"][0] == pytest.approx(1.0, abs=1e-7)
    with pytest.raises(entrain.ParameterError):
        entrain.impulse_events([0.0, 1.0, 0.5], [0.0, 1.0, 2.0], 0.5)
