"""Every example in ``examples/`` runs as a script (a subprocess, Agg backend, no display,
short durations through ``CLOSEDCHAIN_EXAMPLE_DURATION``, figures into a temporary folder) and
prints / writes what it promises. ``monte_carlo_dask.py`` has its own test (a local cluster)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO_ROOT

EXAMPLES = REPO_ROOT / "examples"
SKIP = {"monte_carlo_dask.py"}  # tested on a local Dask cluster elsewhere
# What each example must print and write.
EXPECT = {
    "single_arm_vs_pinocchio.py": (["max relative error, RNEA", "max relative error, CRBA", "Jacobian"], []),
    "load_distribution_bar.py": (["73.575", "24.525", "Example 1", "non-squeezing", "49.050"], []),
    "default_carry.py": (["tracking error, position", "wrote"], ["carry.png", "carry_frame.png", "carry.mcap"]),
    "model_mismatch.py": (["with the ε PI", "without (feedforward only)"], ["model_mismatch.png"]),
    "lqr_carry.py": (["analytic linearize", "speed-up", "closed loop"], []),
    "optimal_distribution.py": (
        ["Example 2, 20 N squeeze", "non-squeezing", "optimal", "would slip", "holds", "min margin"],
        ["optimal_distribution.png"],
    ),
}
NEEDS = {
    "single_arm_vs_pinocchio.py": ["pinocchio"],
    "default_carry.py": ["matplotlib"],
    "model_mismatch.py": ["matplotlib"],
    "optimal_distribution.py": ["matplotlib"],
}


def examples():
    return sorted(p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_") and p.name not in SKIP)


def test_every_example_has_expectations():
    assert set(examples()) == set(EXPECT)


@pytest.mark.parametrize("name", examples())
def test_example_runs(name, tmp_path):
    for module in NEEDS.get(name, []):
        pytest.importorskip(module)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(MPLBACKEND="Agg", CLOSEDCHAIN_EXAMPLE_DURATION="1.0", CLOSEDCHAIN_EXAMPLE_OUT=str(tmp_path))
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path
    )
    assert p.returncode == 0, f"{name} failed:\n{p.stdout}\n{p.stderr}"
    printed, files = EXPECT[name]
    for text in printed:
        assert text in p.stdout, (name, text, p.stdout)
    for f in files:
        out = Path(tmp_path) / f
        assert out.exists() and out.stat().st_size > 10_000, (name, f)
