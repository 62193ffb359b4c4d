"""The DEM from Python: closed-form motions, the paper's pocket against the rolling model,
and Ctrl-C."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import entrain

from conftest import SCENARIOS

R, RHO, K = 0.004, 7850.0, 1e8
M = RHO * 4.0 / 3.0 * math.pi * R**3


def test_free_fall_is_exact():
    # Velocity Verlet integrates a constant acceleration exactly: z = z0 − g t²/2 up to the
    # rounding of 5e4 steps on |z| ≈ 1 m (≈ 5e4 · 1.1e-16 ≈ 6e-12; bound 1e-10).
    e = entrain.Engine(entrain.Law.linear(K, damping_ratio=0.5), dt=2e-6)
    i = e.add_sphere([0.0, 0.0, 1.0], R, RHO)
    e.set_velocity(i, [0.1, 0.0, 0.0])
    e.run_for(0.1)
    assert e.time == pytest.approx(0.1, rel=1e-9)
    x, _, z = e.positions[0]
    assert z == pytest.approx(1.0 - 0.5 * 9.81 * e.time**2, abs=1e-10)
    assert x == pytest.approx(0.1 * e.time, abs=1e-10)
    np.testing.assert_allclose(e.velocities[0], [0.1, 0.0, -9.81 * e.time], atol=1e-10)


def test_a_grain_settles_on_a_fixed_sphere_at_its_static_overlap():
    # At rest on one fixed sphere the spring carries the weight: δ = m g / k.
    law = entrain.Law.linear(K, damping_ratio=0.5)
    e = entrain.Engine(law, bed_centres=[[0.0, 0.0, 0.0]], bed_radii=[R])
    e.add_sphere([0.0, 0.0, 2 * R + 1e-5], R, RHO)
    why = e.run_until(1.0, rest_speed=1e-6, rest_spin=1e-3, rest_duration=0.01)
    assert why == "at_rest"
    overlap = 2 * R - e.positions[0][2]
    # β = 0.5 damps the bounce within a few contact times; at rest the residual speed 1e-6 m/s
    # moves the dashpot force by c·v ≈ 5e-3·... far below 1e-6 of the weight.
    assert overlap == pytest.approx(M * 9.81 / K, rel=1e-6)
    np.testing.assert_allclose(e.contact_forces[0], [0.0, 0.0, M * 9.81], rtol=1e-6, atol=1e-12)
    en = e.energies()
    assert en["stored"] == pytest.approx(0.5 * K * overlap**2, rel=1e-6)


def test_the_papers_pocket_against_the_rolling_model():
    """Pulses of 0.9 and 1.1 times the exact model's critical duration for the crest (λ = 1):
    the DEM grain stays or goes. The DEM and the exact model agree to well under 1 % on this
    pocket (docs/results.md); ±10 % leaves room for the DEM's compliant contacts."""
    pivot = entrain.Pivot.from_scenario(SCENARIOS / "paper.ron")
    settled = entrain.Engine.from_scenario(SCENARIOS / "paper.ron")
    assert len(settled) == 1 and settled.law == "linear+linear+none"
    f_over_w = 4.0
    t_cr = pivot.critical_duration(f_over_w, 1.0)
    # Past the crest the grain rolls on into the next pocket, 4.6 mm away; short of it the
    # centre moves less than the chord to the crest, 2 R sin((π/2 − θ0)/2) = 2.3 mm.
    chord = 2 * pivot.path_radius * math.sin((math.pi / 2 - pivot.theta0) / 2)
    outcomes = []
    for factor in (0.9, 1.1):
        e = settled.copy()
        start = e.positions[0].copy()
        e.add_pulse(0, pivot.downstream, f_over_w * pivot.weight, factor * t_cr)
        why = e.run_until(10 * pivot.t_ff, displacement=1.5 * chord)
        outcomes.append(why)
        if why != "displacement":
            assert np.linalg.norm(e.positions[0] - start) < chord
    assert outcomes == ["time_limit", "displacement"]
    # The copies left the settled engine as it was.
    assert settled.time == pytest.approx(0.002, rel=1e-3)


def test_energy_modes_keep_the_motion_and_the_guard_keeps_the_work():
    """The settled pocket pushed past slip in each energy mode: the modes differ only in the
    bookkeeping, so positions agree bit for bit, and the guard's external work is the account's
    (the same arithmetic), while its losses stay where they were."""
    pivot = entrain.Pivot.from_scenario(SCENARIOS / "paper.ron")
    settled = entrain.Engine.from_scenario(SCENARIOS / "paper.ron")
    runs = {}
    for mode in ("account", "guard", "off"):
        e = settled.copy()
        e.set_energy(mode)
        e.add_pulse(0, pivot.downstream, 4.0 * pivot.weight, 0.05 * pivot.t_ff)
        e.run_for(0.3 * pivot.t_ff)
        runs[mode] = (e.positions.copy(), e.energies())
    for mode in ("guard", "off"):
        np.testing.assert_array_equal(runs[mode][0], runs["account"][0])
    account, guard, before = runs["account"][1], runs["guard"][1], settled.energies()
    assert guard["external_work"] == account["external_work"] > 0
    assert account["viscous"] > before["viscous"]
    assert (guard["viscous"], guard["slip"]) == (before["viscous"], before["slip"])
    with pytest.raises(entrain.ParameterError) as err:
        settled.set_energy("some")
    assert "account" in str(err.value) and err.value.parameter == "mode"


def test_bad_arguments_are_errors_not_crashes():
    e = entrain.Engine(entrain.Law.linear(K, damping_ratio=0.5))
    with pytest.raises(entrain.ParameterError):
        e.add_sphere([0.0, 0.0, float("nan")], R, RHO)
    with pytest.raises(entrain.ParameterError):
        e.add_sphere([0.0, 0.0, 0.0], -R, RHO)
    with pytest.raises(entrain.ParameterError):
        e.set_velocity(3, [0.0, 0.0, 0.0])
    with pytest.raises(entrain.ParameterError):
        entrain.Engine(entrain.Law.linear(K), bed_centres=[[0, 0, 0]], bed_radii=[R, R])
    e.add_sphere([0.0, 0.0, 0.0], R, RHO)
    with pytest.raises(entrain.ParameterError):
        e.add_pulse(0, [0.0, 0.0, 0.0], 1.0, 0.01)
    # A step above the stability limit is refused when resolved, with the limit in the message.
    law = entrain.Law.linear(K, damping_ratio=0.5)
    e = entrain.Engine(law, bed_centres=[[0.0, 0.0, 0.0]], bed_radii=[R], dt=1e-3)
    e.add_sphere([0.0, 0.0, 2 * R], R, RHO)
    with pytest.raises(entrain.SimulationError) as err:
        e.step()
    assert "stability limit" in str(err.value)


def _start(script):
    """The script in a child Python with SIGINT at its default. A shell without job control
    starts a background command (`cmd &`) with SIGINT ignored; a child inherits that, and a
    Python started so installs no KeyboardInterrupt handler: Ctrl-C would then not reach it
    (seen when `.ci/run` itself was started in the background)."""
    return subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def _finish(p, timeout):
    """The child's output once it has exited; one still running after `timeout` (s) is killed
    and fails the test, so that a failure leaves no run behind."""
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, _ = p.communicate()
        pytest.fail(f"still running {timeout} s after Ctrl-C (killed); its output: {out!r}")
    return out


def test_ctrl_c_stops_a_long_run_at_once(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(textwrap.dedent("""
        import sys, time, entrain
        e = entrain.Engine(entrain.Law.linear(1e8, damping_ratio=0.5), dt=1e-6)
        e.add_sphere([0.0, 0.0, 1e6], 0.004, 7850.0)
        print("ready", flush=True)
        t = time.time()
        try:
            e.run_for(1e6)           # hours of stepping
        except KeyboardInterrupt:
            print(f"interrupted after {time.time() - t:.3f} s at t = {e.time:.6f}", flush=True)
            sys.exit(3)
    """))
    p = _start(script)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    out = _finish(p, 30)
    # The slices of stepping between looks at the signals are 50 ms long.
    assert p.returncode == 3, out
    assert time.time() - sent < 2.0
    assert "interrupted" in out


def test_ctrl_c_stops_a_scenario_and_resume_finishes_it(tmp_path):
    out_dir = tmp_path / "paper"
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(f"""
        import sys, entrain
        try:
            entrain.run({str(SCENARIOS / "paper.ron")!r}, out={str(out_dir)!r}, threads=1, force=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        print("finished", flush=True)
    """))
    p = _start(script)
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    out = _finish(p, 60)
    if "finished" in out:
        pytest.skip("the run finished before the signal (a fast machine): nothing to resume")
    assert p.returncode == 3 and "interrupted" in out
    # The units done are kept; resume does the rest and gives the whole table.
    results = entrain.run(SCENARIOS / "paper.ron", out=out_dir, resume=True)
    assert results.rows > 1000
