"""Adding a learner is one file plus one registry line: a learner written outside the package
on :class:`~torchpi2.learners.SamplingLearner` runs through ``train.py``, the protocol's grid and
a checkpoint without any other change."""

import subprocess
import sys
import textwrap

LEARNER = '''
"""Hill climbing on the cost-weighted mean of the explored noise (a test learner)."""

from typing import ClassVar

import torch

from torchpi2.learners import SamplingLearner


class Weighted(SamplingLearner):
    name: ClassVar[str] = "weighted"

    def _delta(self, noise, costs, immediate):
        totals = immediate.sum(-1)  # [R, K]
        low = totals.min(1, keepdim=True).values
        span = (totals.max(1, keepdim=True).values - low).clamp_min(1e-300)
        weights = torch.softmax(-10.0 * (totals - low) / span, dim=1)  # [R, K]
        dense = noise.dense()  # [R, K, T, d, p]
        mean_noise = dense.sum(2) / dense.ne(0).sum(2).clamp_min(1)  # over the explored steps
        delta = (weights[..., None, None] * mean_noise).sum(1)
        return delta, {"learner/weight_max": float(weights.max(1).values.mean())}
'''

RUN = """
import sys

from torchpi2.learners import LEARNERS
from weighted import Weighted

LEARNERS["weighted"] = Weighted  # the one registry line

from torchpi2 import protocol
from torchpi2.cli import main

print("grid", len(protocol.grid("weighted", 15)), len(protocol.grid("pi2", 15)))
sys.exit(main(sys.argv[1:]))
"""


def test_a_new_learner_is_one_file_and_one_registry_line(tmp_path):
    (tmp_path / "weighted.py").write_text(textwrap.dedent(LEARNER))
    (tmp_path / "run.py").write_text(textwrap.dedent(RUN))
    common = ["--learner", "weighted", "--task", "viapoint", "--no-progress", "--plot-every", "0"]
    ck, logs = tmp_path / "w.pt", tmp_path / "runs"
    common += ["--logdir", str(logs)]
    first = subprocess.run(
        [sys.executable, "run.py", *common, "--updates", "20", "--save", str(ck)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert first.returncode == 0, first.stderr
    assert "grid 60 60" in first.stdout  # the sampling learners' grid, as PI²'s
    start, end = (float(x) for x in first.stdout.split("cost ")[-1].split(" after")[0].split(" → "))
    assert end < start / 10
    again = subprocess.run(
        [sys.executable, "run.py", "--resume", str(ck), "--updates", "25", *common[-2:]],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert again.returncode == 0, again.stderr
    assert "after 25 updates" in again.stdout
