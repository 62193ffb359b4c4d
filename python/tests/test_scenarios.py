"""Scenarios from Python against the command line: the same rows, the same errors."""

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import entrain

from conftest import SCENARIOS


def read_csv(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_check_gives_the_papers_pocket():
    info = entrain.check(SCENARIOS / "paper.ron")
    # The paper's tetrahedral pocket of equal spheres: tan θ0 = 2√2, static threshold 1/(2√2).
    assert math.tan(info["theta0"]) == pytest.approx(2 * math.sqrt(2), rel=1e-12)
    assert info["static_threshold"] == pytest.approx(1 / (2 * math.sqrt(2)), rel=1e-12)
    assert info["law"] == "linear+linear+none"
    assert ("thresholds", "Threshold") in [tuple(s) for s in info["studies"]]
    assert info["dt"] > 0 and info["t_ff"] == pytest.approx(math.sqrt(2 * 0.008 / 9.81), rel=1e-12)
    assert "valid" in info["description"]


def test_paper_results_equal_the_cli(cli, tmp_path):
    """The paper scenario run from Python and by the binary: every cell but the wall times."""
    out_cli, out_py = tmp_path / "cli", tmp_path / "py"
    subprocess.run([str(cli), "run", str(SCENARIOS / "paper.ron"), "--out", str(out_cli),
                    "--quiet", "--force"], check=True)
    results = entrain.run(SCENARIOS / "paper.ron", out=out_py, force=True)
    head_cli, rows_cli = read_csv(out_cli / "results.csv")
    head_py, rows_py = read_csv(out_py / "results.csv")
    assert head_cli == head_py
    assert len(rows_cli) == len(rows_py) > 1000
    wall = head_cli.index("wall_s")
    for a, b in zip(rows_cli, rows_py):
        assert a[:wall] + a[wall + 1:] == b[:wall] + b[wall + 1:]
    # The columns returned are the file's, typed.
    assert results.columns == head_py
    assert results.rows == len(rows_py)
    t = head_py.index("t_s")
    for i, r in enumerate(rows_py):
        if r[t] == "":
            assert np.isnan(results["t_s"][i])
        else:
            assert results["t_s"][i] == float(r[t])
    assert set(results["engine"]) >= {"dem", "pivot", "closed_form"}
    assert Path(results.out) == out_py and results.wall_s > 0
    assert any(f.endswith(".png") for f in results.files)
    # read_results gives the same columns back from the folder.
    again = entrain.read_results(out_py)
    assert again.columns == results.columns
    np.testing.assert_array_equal(again["f_over_w"], results["f_over_w"])


def test_results_as_a_dataframe(tmp_path):
    pd = pytest.importorskip("pandas")
    results = entrain.run(SCENARIOS / "tutorial.ron", out=tmp_path / "t", force=True)
    frame = results.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == results.columns and len(frame) == results.rows
    dem = results.where(engine="dem")
    assert dem.rows == int((frame["engine"] == "dem").sum())


def test_an_existing_output_folder_is_refused(tmp_path):
    out = tmp_path / "t"
    entrain.run(SCENARIOS / "tutorial.ron", out=out, force=True)
    with pytest.raises(entrain.OutputExistsError) as e:
        entrain.run(SCENARIOS / "tutorial.ron", out=out)
    assert e.value.path == str(out)
    assert isinstance(e.value, FileExistsError) and isinstance(e.value, entrain.EntrainError)


def scenario_error_of_cli(cli, path: Path) -> str:
    done = subprocess.run([str(cli), "check", str(path)], capture_output=True, text=True)
    assert done.returncode != 0
    return done.stderr


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("density: 7850.0", "density: -1.0", "density"),
        ("tolerance: 1e-3", "tolerance: 1e-3, bogus: 2", "scenario"),  # a syntax error: the file
        ("f_over_w: (0.4, 25.0, 40)", "f_over_w: (0.4, 25.0)", "scenario"),
    ],
)
def test_scenario_errors_carry_file_line_column(cli, paper_copy, old, new, field):
    text = paper_copy.read_text()
    assert old in text
    paper_copy.write_text(text.replace(old, new, 1))
    with pytest.raises(entrain.ScenarioError) as e:
        entrain.check(paper_copy)
    err = e.value
    assert isinstance(err, ValueError)
    assert err.file == str(paper_copy)
    assert err.field.startswith(field)
    # The location is where the edit is (the line of the changed text), and the message is
    # the command line's, word for word.
    line_of_edit = next(i for i, l in enumerate(text.splitlines(), 1) if old in l)
    assert err.line == line_of_edit, (err.line, line_of_edit, str(err))
    assert err.column is not None and err.column >= 1
    assert str(err) in scenario_error_of_cli(cli, paper_copy)


def test_set_overrides_as_on_the_command_line():
    info = entrain.check(SCENARIOS / "paper.ron", set=["density=2650.0"])
    base = entrain.check(SCENARIOS / "paper.ron")
    assert info["mass"] == pytest.approx(base["mass"] * 2650.0 / 7850.0, rel=1e-12)
    with pytest.raises(entrain.ParameterError):
        entrain.check(SCENARIOS / "paper.ron", set=["no equals sign"])


def test_a_bad_record_file_names_its_line(tmp_path):
    for sub in ("contacts", "beds"):
        import shutil
        shutil.copytree(SCENARIOS / sub, tmp_path / sub)
    (tmp_path / "data").mkdir()
    lines = (SCENARIOS / "data" / "gusts.csv").read_text().splitlines()
    lines[5] = "0.010,abc,0.0,0.0"  # line 6 of the file
    (tmp_path / "data" / "gusts.csv").write_text("\n".join(lines[:50]) + "\n")
    text = (SCENARIOS / "record.ron").read_text()
    start = text.index("        Record((\n            name: \"turbulent\"")
    end = text.index("    ],\n", start)
    (tmp_path / "record.ron").write_text(text[:start] + text[end:])
    with pytest.raises(entrain.RecordError) as e:
        entrain.run(tmp_path / "record.ron", out=tmp_path / "out", force=True)
    assert e.value.line == 6 and e.value.column == "u_m_s", str(e.value)
    assert e.value.file.endswith("gusts.csv")
