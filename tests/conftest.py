"""Shared test helpers."""

import subprocess
import sys
from pathlib import Path

import pytest
import torch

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


def pi2_for(task, runs: int = 5, seed: int = 0):
    """PI² with the task's default roll-outs, reuse and noise, from θ + N(0, 0.1²) per run (as
    ``train.py`` starts it); returns the learner and its seeded generator."""
    from torchpi2 import PI2

    gen = torch.Generator().manual_seed(seed)
    theta = task.initial_theta()
    theta = theta + 0.1 * torch.randn(runs, *theta.shape, generator=gen, dtype=theta.dtype)
    learner = PI2(
        task.dmp,
        theta,
        rollouts=task.default_rollouts,
        reuse=task.default_reuse,
        noise_std=task.noise_std(task.default_noise),
        control_weight=task.control_weight,
    )
    return learner, gen
