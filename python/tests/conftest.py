"""Shared fixtures: the repository, its scenarios and the command-line binary to compare with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli() -> Path:
    """The ``entrain`` binary: $ENTRAIN_BIN, else target/release/entrain, built when absent."""
    given = os.environ.get("ENTRAIN_BIN")
    path = Path(given) if given else REPO / "target" / "release" / "entrain"
    if not path.exists():
        if shutil.which("cargo") is None:
            pytest.skip("no entrain binary and no cargo to build it (set ENTRAIN_BIN)")
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "entrain"],
                       cwd=REPO, check=True)
    return path


@pytest.fixture()
def paper_copy(tmp_path: Path) -> Path:
    """A copy of the paper scenario with its law and bed, in a temporary folder to edit."""
    for sub in ("contacts", "beds"):
        shutil.copytree(SCENARIOS / sub, tmp_path / sub)
    shutil.copy(SCENARIOS / "paper.ron", tmp_path / "paper.ron")
    return tmp_path / "paper.ron"
