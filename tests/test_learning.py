"""Seeded PI² runs learn the 1-DOF tasks within a stated budget, deterministically."""

import pytest
import torch
from conftest import pi2_for

from torchpi2 import Reach, ViaPoint


def run(task, updates, seed=0, runs=5):
    learner, gen = pi2_for(task, runs, seed)
    return learner, learner.learn(task, updates, gen).costs


@pytest.mark.parametrize("seed", [0, 1])
def test_pi2_cuts_viapoint_cost_100x_in_40_updates(seed):
    # Budget: 40 updates × 15 roll-outs = 600 roll-outs; measured ≥ 2.8e4× on seeds 0-2.
    _, costs = run(ViaPoint(), 40, seed)
    assert costs[0].min() > 1.5e7  # the initial minimum-jerk movement misses G by about 0.43
    assert bool((costs[-1] < costs[0] / 100).all())


def test_pi2_cuts_reaching_cost_50x_in_60_updates():
    # Budget: 60 updates × 15 roll-outs; measured ≥ 118× on seeds 0-2 (5.75e6 → about 4e4).
    _, costs = run(Reach(), 60)
    assert bool((costs[-1] < costs[0] / 50).all())


def test_pi2_viapoint_passes_through_the_via_point():
    task = ViaPoint()
    learner, _ = run(task, 40, runs=2)
    y = task.rollout(learner.theta[:, None]).position[:, task.via_index, 0]
    assert bool(((y - 0.25).abs() < 5e-3).all())  # measured 1.3 and 2.3 mm


def test_same_seed_gives_bit_identical_theta():
    a, _ = run(ViaPoint(), 5, seed=7)
    b, _ = run(ViaPoint(), 5, seed=7)
    c, _ = run(ViaPoint(), 5, seed=8)
    assert torch.equal(a.theta, b.theta)
    assert not torch.equal(a.theta, c.theta)
