"""PI² update equations (Table 2) and the Learner base machinery."""

import math
from types import SimpleNamespace

import pytest
import torch

from torchpi2.dmp import DMP
from torchpi2.learners import PI2, NonFiniteCostError
from torchpi2.learners.core import Candidates, cost_to_go, projection_coefficients
from torchpi2.learners.pi2 import path_integral_weights, time_weights

F64 = torch.float64


def tiny_dmp():
    """Two time steps, two basis functions: g_0 = (1, 0), g_1 = (1, 1)."""
    return SimpleNamespace(
        dof=1,
        n_basis=2,
        n_steps=2,
        dtype=F64,
        device=torch.device("cpu"),
        basis=torch.tensor([[1.0, 0.0], [1.0, 1.0]], dtype=F64),
        kernels=torch.tensor([[1.0, 0.5], [0.5, 1.0]], dtype=F64),
        times=torch.tensor([0.01, 0.02], dtype=F64),
        most_active=lambda: torch.tensor([0, 1]),
    )


NOISE = torch.tensor([[[[2.0, 0.0]], [[1.0, 1.0]]], [[[0.0, 4.0]], [[-1.0, 3.0]]]], dtype=F64)[None]
"""ε [R=1, K=2, T=2, d=1, p=2]."""
COSTS = torch.tensor([[[1.0, 0.0], [3.0, 0.0]]], dtype=F64)
"""q [R=1, K=2, T=2]."""


def test_pi2_update_matches_hand_computation_without_control_cost():
    # S_t0 = (1, 3) → P = (1, e^-10)/(1 + e^-10); S_t1 = (0, 0) → uniform.
    # M_0 ε = (2, 0) and (0, 0); M_1 ε = (1, 1) for both roll-outs.
    # δθ_0 = (2 P_0, 0), δθ_1 = (1, 1); weights (N - i) w: t0 (2, 1), t1 (0.5, 1).
    learner = PI2(tiny_dmp(), torch.zeros(1, 2, dtype=F64), rollouts=2, noise_std=1.0)
    learner.tell(Candidates(NOISE, NOISE), COSTS)
    p0 = 1 / (1 + math.exp(-10))
    expected = [(2 * 1 * 2 * p0 + 1 * 0.5 * 1) / (2 * 1 + 1 * 0.5), (0 + 1 * 1 * 1) / (2 * 0.5 + 1)]
    assert learner.theta[0, 0].tolist() == pytest.approx(expected, rel=1e-12)


def test_pi2_update_matches_hand_computation_with_projected_control_cost():
    # θ = (1, 0), r = 2: per-step control cost |θ + M ε|²: t0: 9 and 1; t1: 5 and 5.
    # S_t0 = (1 + 9 + 5, 3 + 1 + 5) = (15, 9) → roll-out 1 wins: P_0 = e^-10 / (1 + e^-10).
    theta = torch.tensor([[1.0, 0.0]], dtype=F64)
    learner = PI2(tiny_dmp(), theta, rollouts=2, noise_std=1.0, control_weight=2.0)
    learner.tell(Candidates(theta + NOISE, NOISE), COSTS)
    p0 = math.exp(-10) / (1 + math.exp(-10))
    delta = [(2 * 2 * p0 + 0.5) / 2.5, 0.5]
    assert learner.theta[0, 0].tolist() == pytest.approx([1 + delta[0], delta[1]], rel=1e-12)


def test_weights_sum_to_one_and_prefer_low_cost():
    S = torch.rand(3, 15, 50, dtype=F64, generator=torch.Generator().manual_seed(0)) * 1e6
    P = path_integral_weights(S)
    assert torch.allclose(P.sum(-2), torch.ones(3, 50, dtype=F64), atol=1e-12)
    best, worst = S.argmin(-2), S.argmax(-2)
    assert bool(
        (P.gather(-2, best[:, None]) / P.gather(-2, worst[:, None]) > math.exp(10) * 0.999).all()
    )


def test_equal_costs_give_uniform_weights():
    P = path_integral_weights(torch.full((4, 6, 5), 7.0, dtype=F64))
    assert torch.equal(P, torch.full_like(P, 1 / 6))


def test_weights_ignore_cost_offset_and_scale():
    S = torch.tensor([[1.0, 2.0, 4.0]], dtype=F64).T
    assert torch.allclose(path_integral_weights(S), path_integral_weights(1000 * S + 5), atol=1e-14)


def projected_noise(noise: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
    """M_t ε_t ``[..., T, d, p]`` from the projection coefficients."""
    return projection_coefficients(noise, basis)[..., None] * basis[:, None, :]


def test_cost_to_go_and_projection():
    assert cost_to_go(torch.tensor([1.0, 2.0, 3.0])).tolist() == [6.0, 5.0, 3.0]
    basis = torch.tensor([[3.0, 4.0]], dtype=F64)
    proj = projected_noise(torch.tensor([[[1.0, 0.0]]], dtype=F64), basis)
    assert proj[0, 0].tolist() == pytest.approx([9 / 25, 12 / 25])
    # M is idempotent: projecting twice changes nothing.
    assert torch.allclose(projected_noise(proj, basis), proj)


def test_time_weights_weight_early_steps_more():
    # (N - i) w_j,i normalised: with equal kernels, 3 : 2 : 1 over three steps.
    kernels = torch.ones(3, 1, dtype=F64)
    assert time_weights(kernels)[:, 0].tolist() == pytest.approx([3 / 6, 2 / 6, 1 / 6])


def make_learner(**kw):
    dmp = DMP([0.0], [1.0])
    theta = dmp.fit_minimum_jerk()
    return PI2(dmp, theta.expand(2, -1, -1), **{"rollouts": 4, "noise_std": 10.0, **kw})


def test_nan_cost_names_rollout_and_step_and_keeps_theta():
    learner = make_learner()
    before = learner.theta.clone()
    ask = learner.ask(torch.Generator().manual_seed(0))
    costs = torch.zeros(2, 4, learner.dmp.n_steps, dtype=F64)
    costs[1, 3, 17] = float("nan")
    with pytest.raises(NonFiniteCostError, match=r"roll-out 3 \(run 1\) is nan at time step 17"):
        learner.tell(ask, costs)
    assert torch.equal(learner.theta, before) and learner.updates == 0


def test_reuse_keeps_best_rollouts_and_reexpresses_their_noise():
    learner = make_learner(rollouts=4, reuse=2)
    gen = torch.Generator().manual_seed(1)
    first = learner.ask(gen)
    assert first.params.shape[1] == 4
    costs = torch.zeros(2, 4, learner.dmp.n_steps, dtype=F64)
    costs[:, :, -1] = torch.tensor([[5.0, 1.0, 9.0, 2.0], [0.5, 7.0, 3.0, 0.1]], dtype=F64)
    theta_old = learner.theta.clone()
    learner.tell(first, costs)
    kept_params, kept_q = learner._kept
    assert torch.equal(kept_params.dense()[0], first.params[0, [1, 3]])
    assert torch.equal(kept_params.dense()[1], first.params[1, [3, 0]])
    assert torch.equal(kept_q[1, :, -1], torch.tensor([0.1, 0.5], dtype=F64))
    second = learner.ask(gen)
    assert second.params.shape[1] == 2  # 2 new + 2 kept
    assert not torch.equal(learner.theta, theta_old)
    learner.tell(second, torch.zeros(2, 2, learner.dmp.n_steps, dtype=F64))
    assert learner.total_rollouts == 6


def test_bad_learner_settings():
    with pytest.raises(ValueError, match="at least 2 roll-outs"):
        make_learner(rollouts=1)
    with pytest.raises(ValueError, match="noise std must be positive"):
        make_learner(noise_std=0.0)
    with pytest.raises(ValueError, match="reuse"):
        make_learner(rollouts=4, reuse=4)
    with pytest.raises(ValueError, match="theta must be"):
        PI2(DMP([0.0], [1.0]), torch.zeros(3, 5, dtype=F64))


def test_state_dict_round_trip_continues_identically():
    a = make_learner(reuse=1)
    gen = torch.Generator().manual_seed(3)
    objective = lambda params: a.dmp.rollout(params).position.sub(0.5).square().sum(-1)  # noqa: E731
    for _ in range(3):
        a.update(objective, gen)
    state, gen_state = a.state_dict(), gen.get_state()
    b = make_learner(reuse=1)
    b.load_state_dict(state)
    gen_b = torch.Generator().manual_seed(99)
    gen_b.set_state(gen_state)
    for _ in range(3):
        a.update(objective, gen)
        b.update(objective, gen_b)
    assert torch.equal(a.theta, b.theta)
    with pytest.raises(ValueError, match="theta"):
        make_learner().load_state_dict({**state, "theta": torch.zeros(5, 1, 10)})


def test_linear_annealing_of_the_noise():
    learner = make_learner(anneal_updates=10, anneal_min=0.2)
    gen = torch.Generator().manual_seed(0)
    objective = lambda params: learner.dmp.rollout(params).position.square().sum(-1)  # noqa: E731
    stds = []
    for _ in range(12):
        stds.append(float(learner.current_std()[0]))
        learner.update(objective, gen)
    assert stds[:3] == pytest.approx([10.0, 9.0, 8.0])
    assert stds[8:] == pytest.approx([2.0, 2.0, 2.0, 2.0])  # floor at anneal_min × 10


def test_task_default_reuse_is_dropped_for_on_policy_learners():
    from torchpi2.jobs import TrainConfig, fill_defaults

    assert fill_defaults(TrainConfig(task="dog", learner="pi2")).reuse == 5
    assert fill_defaults(TrainConfig(task="dog", learner="reinforce", learning_rate=1.0)).reuse == 0


def test_a_restored_state_tells_the_same_candidates_again_identically():
    """load_state_dict puts the learner back before a tell, so the same candidates can be told
    again (what a benchmark of tell does) and give the same θ."""
    learner = make_learner()
    gen = torch.Generator().manual_seed(5)
    objective = lambda params: learner.dmp.rollout(params).position.sub(0.5).square().sum(-1)  # noqa: E731
    learner.update(objective, gen)
    state = learner.state_dict()
    candidates = learner.ask(gen)
    costs = objective(candidates.params)
    learner.tell(candidates, costs)
    first = learner.theta.clone()
    with pytest.raises(ValueError, match="told already"):
        learner.tell(candidates, costs)
    learner.load_state_dict(state)
    learner.tell(candidates, costs)
    assert torch.equal(learner.theta, first)
