"""Every update checks the new θ, its noiseless cost and δθ for finiteness; a non-finite one
leaves the learner's state exactly as it was, in the checkpoint too."""

from __future__ import annotations

import json

import pytest
import torch

from torchpi2.checkpoints import load_checkpoint
from torchpi2.jobs import TrainConfig, TrainingError, build
from torchpi2.learners import EXPLORING as EXPLORING_LEARNERS
from torchpi2.learners import LEARNERS
from torchpi2.learners.core import NonFiniteCostError, UpdateError
from torchpi2.tasks import TASKS
from torchpi2.training import train

EXPLORING = sorted(EXPLORING_LEARNERS)


def state_equal(a: dict, b: dict) -> bool:
    """Two learner state dicts hold the same values (tensors bit for bit)."""
    if a.keys() != b.keys():
        return False
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, torch.Tensor):
            if not torch.equal(x, y):
                return False
        elif isinstance(x, tuple | list):
            if len(x) != len(y) or not all(
                (u is None and v is None) or torch.equal(u, v) for u, v in zip(x, y, strict=True)
            ):
                return False
        elif x != y:
            return False
    return True


class DivergedEvaluation:
    """The task's costs for roll-outs, but an infinite noiseless cost after update ``at``."""

    takes_held_params = True

    def __init__(self, task, at: int) -> None:
        self.task, self.at, self.calls = task, at, 0

    def __call__(self, params):
        q = self.task(params)
        if q.shape[1] == 1:  # the noiseless evaluation [R, 1, T]
            self.calls += 1
            if self.calls > self.at:
                q = q.clone()
                q[-1, 0, -1] = float("inf")
        return q


@pytest.mark.parametrize("learner", [*EXPLORING, "backprop"])
def test_a_diverged_update_leaves_the_whole_learner_state_as_it_was(learner):
    task = "reach" if LEARNERS[learner].unsuitable(TASKS["reach"]) is None else "viapoint"
    config = TrainConfig(task=task, learner=learner, runs=2, updates=5, seed=1)
    job = build(config)
    # backprop evaluates twice per update (its gradient, then θ after the step): its third
    # update's step is taken, then its evaluation diverges.
    objective = DivergedEvaluation(job.task, at=5 if learner == "backprop" else 2)
    for _ in range(2):
        job.learner.update(objective, job.generator)
    before = job.learner.state_dict()
    with pytest.raises(UpdateError, match=r"(diverged|not finite).*theta left unchanged"):
        job.learner.update(objective, job.generator)
    assert state_equal(job.learner.state_dict(), before)


def test_a_divergent_learning_rate_keeps_the_last_finite_theta_in_the_checkpoint(tmp_path):
    ck = tmp_path / "ck.pt"
    config = TrainConfig(
        learner="reinforce", learning_rate=1e308, save=str(ck), logdir=str(tmp_path), progress=False
    )
    initial = build(config).learner.theta
    with pytest.raises(TrainingError, match=r"update 1 failed: .*not finite.*theta left unchanged"):
        train(config)
    state = load_checkpoint(ck)
    assert state["learner"]["updates"] == 0
    assert torch.equal(state["learner"]["theta"], initial)  # exactly as it was
    (run_dir,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["failure"].startswith("update 1 failed") and len(summary["costs"]) == 1


def test_finite_costs_whose_sum_overflows_are_a_failed_update():
    job = build(TrainConfig(runs=2, updates=3))
    theta = job.learner.theta.clone()

    def huge(params):
        return torch.full((2, 15, job.task.dmp.n_steps), 1e307, dtype=torch.float64)

    with pytest.raises(NonFiniteCostError, match=r"total cost of roll-out 0 \(run 0\) overflows"):
        job.learner.update(huge, job.generator)
    assert torch.equal(job.learner.theta, theta) and job.learner.updates == 0


def test_a_step_that_overflows_theta_is_refused_before_it_is_taken():
    job = build(TrainConfig(learner="gpomdp", learning_rate=1e308, runs=2, updates=3))
    theta = job.learner.theta.clone()
    with pytest.raises(UpdateError, match="not finite"):
        job.learner.update(job.task, job.generator)
    assert torch.equal(job.learner.theta, theta)


def test_finite_totals_whose_sum_overflows_are_not_a_failure():
    # The checks first sum all totals; a sum that overflows only sends them to the element-wise
    # checks, which find every cost and total finite.
    job = build(TrainConfig(runs=2, updates=3))
    T = job.task.dmp.n_steps

    def large(params):
        return torch.full((2, 15, T), 1e307 / T, dtype=torch.float64)

    metrics = job.learner.update(large, job.generator)
    assert job.learner.updates == 1 and metrics["charts/rollout_cost_mean"] > 9e306
