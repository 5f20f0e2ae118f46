"""Exploration std per time step and DOF (``noise_std`` of shape ``[T, d]``)."""

import pytest
import torch

from torchpi2 import PI2
from torchpi2.dmp import DMP
from torchpi2.learners import Reinforce


@pytest.fixture
def dmp():
    return DMP(torch.zeros(2).double(), torch.ones(2).double(), 0.5, 0.01, 5)


@pytest.mark.parametrize("mode", ["active", "constant"])
def test_uniform_per_step_std_draws_the_same_noise_as_a_number(dmp, mode):
    theta = torch.zeros(3, 2, 5, dtype=torch.float64)
    a = PI2(dmp, theta, rollouts=4, noise_std=7.0, exploration=mode)
    b = PI2(dmp, theta, rollouts=4, noise_std=torch.full((50, 2), 7.0).double(), exploration=mode)
    ea = a.ask(torch.Generator().manual_seed(3))
    eb = b.ask(torch.Generator().manual_seed(3))
    assert torch.equal(ea.noise, eb.noise)


def test_per_step_std_scales_each_step_and_dof(dmp):
    std = torch.zeros(50, 2, dtype=torch.float64)
    std[10:30, 1] = 5.0
    std[30:, 1] = 0.5
    learner = PI2(dmp, torch.zeros(2, 5).double(), rollouts=200, noise_std=std)
    noise = learner.ask(torch.Generator().manual_seed(0)).noise  # [1, 200, 50, 2, 5]
    assert noise.shape == (1, 200, 50, 2, 5)
    assert bool((noise[..., 0, :] == 0).all()) and bool((noise[:, :, :10] == 0).all())
    # One basis function is perturbed per step; its std is the step's.
    active = noise.sum(-1)[0]  # [K, T, d]
    assert active[:, 10:30, 1].square().mean().sqrt() == pytest.approx(5.0, rel=0.15)
    assert active[:, 30:, 1].square().mean().sqrt() == pytest.approx(0.5, rel=0.15)


def test_scores_with_a_per_step_std(dmp):
    std = torch.zeros(50, 2, dtype=torch.float64)
    std[20:, :] = 2.0
    learner = Reinforce(dmp, torch.zeros(2, 5).double(), rollouts=8, noise_std=std)
    noise = learner.ask(torch.Generator().manual_seed(1)).noise
    scores = learner.scores(noise)
    assert bool(torch.isfinite(scores).all()) and bool((scores[:, :, :20] == 0).all())
    draw = learner.sampler.draw_starts.clone()
    draw[:20] = False
    torch.testing.assert_close(scores[:, :, draw], noise[:, :, draw] / 4.0)


@pytest.mark.parametrize(
    ("std", "match"),
    [
        (torch.ones(49, 2), r"\[T=50, d=2\]"),
        (-torch.ones(50, 2), ">= 0"),
        (torch.zeros(50, 2), "not all zero"),
        (torch.full((50, 2), float("nan")), "finite"),
    ],
)
def test_bad_per_step_std_is_refused(dmp, std, match):
    with pytest.raises(ValueError, match=match):
        PI2(dmp, torch.zeros(2, 5).double(), noise_std=std.double())


def test_logged_std_is_the_mean_of_the_explored_entries(dmp):
    std = torch.zeros(50, 2, dtype=torch.float64)
    std[10:30, 1] = 5.0
    learner = PI2(dmp, torch.zeros(2, 5).double(), rollouts=4, noise_std=std)
    assert learner.hparams()["noise_std"] == 5.0
    candidates = learner.ask(torch.Generator().manual_seed(0))
    metrics = learner.tell(candidates, torch.ones(1, 4, 50, dtype=torch.float64))
    assert metrics["charts/noise_std"] == 5.0
