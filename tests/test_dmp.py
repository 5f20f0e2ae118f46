"""DMP roll-outs, minimum-jerk imitation and exploration noise."""

import pytest
import torch

from torchpi2.dmp import DMP, minimum_jerk, phase_segments
from torchpi2.learners.noise import NoiseSampler


@pytest.mark.parametrize("dof", [1, 3, 10])
def test_linear_rollout_equals_euler_loop(dof):
    gen = torch.Generator().manual_seed(dof)
    dmp = DMP(
        torch.rand(dof, generator=gen, dtype=torch.float64),
        torch.rand(dof, dtype=torch.float64, generator=gen) + 1,
    )
    theta = dmp.fit_minimum_jerk()
    params = theta + 50 * torch.randn(
        4, 3, dmp.n_steps, dof, dmp.n_basis, generator=gen, dtype=torch.float64
    )
    fast, slow = dmp.rollout(params), dmp.rollout_loop(params)
    assert fast.position.shape == (4, 3, dmp.n_steps, dof)
    for a, b in [
        (fast.position, slow.position),
        (fast.velocity, slow.velocity),
        (fast.acceleration, slow.acceleration),
    ]:
        assert torch.allclose(a, b, rtol=0, atol=1e-10)


def test_constant_parameters_broadcast_over_time():
    dmp = DMP([0.0, 0.5], [1.0, -0.5])
    theta = torch.randn(2, dmp.n_basis, dtype=torch.float64)
    const = dmp.rollout(theta[None])
    full = dmp.rollout(theta.expand(dmp.n_steps, 2, dmp.n_basis))
    assert const.position.shape == (dmp.n_steps, 2)
    assert torch.allclose(const.position, full.position, atol=1e-12)


def test_zero_theta_is_a_critically_damped_spring_to_the_goal():
    dmp = DMP([0.0, 1.0], [1.0, -2.0], duration=2.0)
    out = dmp.rollout(torch.zeros(1, 2, dmp.n_basis, dtype=torch.float64))
    error = (dmp.goal - out.position).abs() / (dmp.goal - dmp.y0).abs()
    assert bool((error.diff(dim=0) <= 0).all())  # no overshoot
    # Natural frequency sqrt(α_z β_z) · 0.5 / duration: e^-6.25 (1 + 6.25) ≈ 1.4% left at the end.
    assert 0.005 < float(error[-1].max()) < 0.02


def test_minimum_jerk_fit_error():
    dmp = DMP([0.0, 0.2], [1.0, 1.8])
    theta = dmp.fit_minimum_jerk()
    out = dmp.rollout(theta[None])
    target = minimum_jerk(dmp.y0, dmp.goal, dmp.times, dmp.duration)
    err = (out.position - target.position).abs().max() / (dmp.goal - dmp.y0).abs().max()
    assert err < 5e-3  # measured 3.2e-3 of the amplitude with 10 basis functions
    # θ of a minimum-jerk fit is of the order of the spring's pull α_z β_z (g - y0) = 156.
    assert 100 < theta.abs().max() < 1000


def test_minimum_jerk_polynomial_endpoints():
    t = torch.linspace(0, 0.5, 11, dtype=torch.float64)
    mj = minimum_jerk(torch.tensor([0.0]), torch.tensor([2.0]), t, 0.5)
    assert mj.position[0, 0] == 0 and mj.position[-1, 0] == pytest.approx(2.0)
    assert mj.velocity[0, 0] == 0 and mj.velocity[-1, 0] == pytest.approx(0.0, abs=1e-12)
    assert mj.position[5, 0] == pytest.approx(1.0)  # symmetric about the midpoint


def test_bad_shapes_raise():
    dmp = DMP([0.0], [1.0])
    with pytest.raises(ValueError, match="parameters must be"):
        dmp.rollout(torch.zeros(3, 1, 7, dtype=torch.float64))
    with pytest.raises(ValueError, match="time steps"):
        dmp.rollout(torch.zeros(7, 1, 10, dtype=torch.float64))
    with pytest.raises(ValueError, match="DOFs"):
        DMP([0.0, 1.0], [1.0])


def test_phase_segments():
    ids = phase_segments(torch.tensor([0, 0, 1, 1, 1, 2, 3, 3]))
    assert ids.tolist() == [0, 0, 1, 1, 1, 2, 3, 3]


def test_active_noise_is_held_on_the_most_active_basis_function():
    dmp = DMP([0.0, 0.0], [1.0, 1.0])
    sampler = NoiseSampler(dmp, "active")
    noise = sampler.sample(
        (5, 7), torch.tensor([2.0, 3.0], dtype=torch.float64), torch.Generator().manual_seed(0)
    ).dense()
    assert noise.shape == (5, 7, dmp.n_steps, 2, dmp.n_basis)
    active = dmp.most_active()
    nonzero = noise != 0
    assert bool((nonzero.sum(-1) == 1).all())  # exactly one component per step and DOF
    assert bool((nonzero.float().argmax(-1) == active[:, None]).all())
    value = noise.sum(-1)  # [5, 7, T, 2]
    same = active[1:] == active[:-1]
    assert torch.equal(value[..., 1:, :][..., same, :], value[..., :-1, :][..., same, :])
    assert bool((value[..., 1:, :][..., ~same, :] != value[..., :-1, :][..., ~same, :]).all())
    # Per-DOF std: 35 draws × 10 segments per DOF is enough to tell 2 from 3.
    per_dof = noise.sum(-1)[:, :, sampler.draw_starts].std(dim=(0, 1, 2))
    assert 1.6 < per_dof[0] < 2.4 and 2.5 < per_dof[1] < 3.5


def test_constant_noise_mode():
    dmp = DMP([0.0], [1.0])
    noise = (
        NoiseSampler(dmp, "constant")
        .sample((3, 4), torch.ones(1, dtype=torch.float64), torch.Generator().manual_seed(0))
        .dense()
    )
    assert bool((noise != 0).all())
    assert torch.equal(noise[:, :, :1].expand_as(noise), noise)
    with pytest.raises(ValueError, match="unknown exploration mode"):
        NoiseSampler(dmp, "bogus")
