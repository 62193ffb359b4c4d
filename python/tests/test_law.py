"""Contact laws from Python against their closed forms."""

import math

import numpy as np
import pytest

import entrain

from conftest import SCENARIOS

R, RHO = 0.004, 7850.0
M = RHO * 4.0 / 3.0 * math.pi * R**3


def test_linear_spring_dashpot():
    # Table 1: k = 1e8 N/m, β = 0.5; against a fixed sphere the dashpot mass is the grain's:
    # F = k δ + 2 β √(m k) δ'.
    law = entrain.Law.linear(1e8, damping_ratio=0.5)
    delta = np.array([1e-7, 1e-6, 5e-6])
    vn = np.array([0.0, 0.01, -0.02])
    out = law.evaluate(delta, vn, radius=R, density=RHO)
    c = 2 * 0.5 * math.sqrt(M * 1e8)
    np.testing.assert_allclose(out["normal_force"], 1e8 * delta + c * vn, rtol=1e-12)
    np.testing.assert_allclose(out["elastic_normal_force"], 1e8 * delta, rtol=1e-12)
    np.testing.assert_allclose(out["stored_energy"], 0.5 * 1e8 * delta**2, rtol=1e-12)


def test_hertz_elastic_force():
    # F = (4/3) E* √R* δ^{3/2}, E* = E / (2 (1 − ν²)) for equal materials, R* = R/2.
    e, nu = 7e10, 0.25
    law = entrain.Law.hertz(e, nu, restitution=0.9)
    delta = np.logspace(-9, -6, 7)
    out = law.evaluate(delta, 0.0, radius=R)
    e_star = e / (2 * (1 - nu**2))
    want = 4.0 / 3.0 * e_star * math.sqrt(R / 2) * delta**1.5
    np.testing.assert_allclose(out["elastic_normal_force"], want, rtol=1e-12)


def test_coulomb_cap_along_a_sliding_path():
    # One contact sliding at constant speed v: the shear spring loads as k_s v t until it
    # reaches μ F_n, then slides at the cap (no shear dashpot here).
    k, mu, v, dt = 1e8, 0.5, 1e-3, 1e-6
    law = entrain.Law.linear(k, damping_ratio=0.0, friction=mu)
    n = 400
    delta = np.full(n, 1e-6)
    out = law.evaluate(delta, 0.0, np.full(n, v), dt=dt, history=True)
    ft, fn = -out["tangential_force"], out["normal_force"]
    steps_to_cap = mu * fn[0] / (k * v * dt)  # 500 steps for these numbers
    assert fn[0] == pytest.approx(100.0)
    i = np.arange(1, n + 1)
    elastic = np.minimum(k * v * dt * i, mu * fn)
    np.testing.assert_allclose(ft, elastic, rtol=1e-9)
    assert not out["sliding"][: int(min(steps_to_cap, n)) - 1].any()
    long = law.evaluate(np.full(800, 1e-6), 0.0, np.full(800, v), dt=dt, history=True)
    assert long["sliding"][-1] and -long["tangential_force"][-1] == pytest.approx(mu * 100.0, rel=1e-12)


def test_laws_from_ron_and_their_errors(tmp_path):
    law = entrain.Law.from_ron("(normal: Linear(stiffness: 1e8, damping: CriticalRatio(0.5)))")
    assert law.name == "linear+none+none"
    assert entrain.Law.from_ron(law.ron).ron == law.ron
    f = tmp_path / "law.ron"
    f.write_text("(\n    normal: Linear(stiffness: -1e8, damping: CriticalRatio(0.5)),\n)\n")
    with pytest.raises(entrain.ParameterError) as e:
        entrain.Law.from_file(f)
    assert "stiffness" in str(e.value)
    f.write_text("(\n    normal: Linear(stiffness: 1e8, damping: CriticalRatio(0.5)),\n    bogus: 1,\n)\n")
    with pytest.raises(entrain.ScenarioError) as e:
        entrain.Law.from_file(f)
    assert (e.value.line, e.value.column) == (3, 5) and e.value.file == str(f)
    with pytest.raises(entrain.ParameterError):
        law.evaluate([1e-6, -1e-6])
    with pytest.raises(entrain.ParameterError):
        law.evaluate([1e-6, 2e-6], [0.0, 0.0, 0.0])
    assert entrain.Law.from_scenario(SCENARIOS / "paper.ron").name == "linear+linear+none"
