"""Shared test helpers."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_train(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """``python train.py ARGS`` in ``cwd``; its exit status, stdout and stderr."""
    return subprocess.run(
        [sys.executable, str(ROOT / "train.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture
def train_cli():
    """:func:`run_train`, as a fixture."""
    return run_train
