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


def python_prints(code: str) -> str:
    """The standard output of ``python -c CODE`` in a fresh interpreter (imports start from
    nothing), run in the repository; fails the test if it exits with an error."""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture
def train_cli():
    """:func:`run_train`, as a fixture."""
    return run_train


def pi2_for(task, runs: int = 5, seed: int = 0):
    """PI² with the task's default roll-outs, reuse and noise std, from θ + N(0, 0.1²) per run,
    built as ``train.py`` builds it; returns the learner and its seeded generator."""
    from torchpi2.jobs import TrainConfig, build

    config = TrainConfig(
        task=task.name,
        runs=runs,
        seed=seed,
        noise_std=type(task).default_noise_std,
        reuse=type(task).default_reuse,
        anneal=False,
    )
    job = build(config, task)
    return job.learner, job.generator
