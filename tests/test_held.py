"""The compact exploration form HeldParams: every quantity equals its dense [..., T, d, p] value."""

import pytest
import torch

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners import ENAC, GPOMDP, PI2, PoWER, Reinforce
from torchpi2.learners.core import cost_to_go, projection_coefficients
from torchpi2.learners.noise import NoiseSampler
from torchpi2.learners.pi2 import path_integral_weights, time_weights

F64 = torch.float64
MODES = ["active", "constant"]


def draw(mode: str, dof: int = 3, batch: tuple[int, ...] = (2, 5)) -> tuple[DMP, HeldParams]:
    dmp = DMP(torch.zeros(dof), torch.ones(dof))
    std = torch.linspace(1.0, 3.0, dof, dtype=F64)
    noise = NoiseSampler(dmp, mode).sample(batch, std, torch.Generator().manual_seed(0))
    return dmp, noise


def close(a: torch.Tensor, b: torch.Tensor) -> bool:
    return torch.allclose(a, b, rtol=1e-12, atol=1e-12 * float(b.abs().max()))


@pytest.mark.parametrize("mode", MODES)
def test_compact_products_equal_dense_ones(mode):
    dmp, noise = draw(mode)
    theta = torch.randn(2, 1, 3, dmp.n_basis, dtype=F64, generator=torch.Generator().manual_seed(1))
    params = noise.shift(100 * theta)
    dense = params.dense()  # [2, 5, T, 3, p]
    assert dense.shape == params.shape == (2, 5, dmp.n_steps, 3, dmp.n_basis)
    assert close(params.dot(dmp.basis), (dense * dmp.basis[:, None, :]).sum(-1))
    assert close(params.square_norm().expand(2, 5, -1, -1), dense.square().sum(-1))
    assert close(
        projection_coefficients(noise, dmp.basis), projection_coefficients(noise.dense(), dmp.basis)
    )
    for name in ("position", "velocity", "acceleration"):
        assert close(getattr(dmp.rollout(params), name), getattr(dmp.rollout(dense), name))


@pytest.mark.parametrize("mode", MODES)
def test_select_cat_and_wrap_keep_the_dense_values(mode):
    dmp, noise = draw(mode)
    index = torch.tensor([[4, 1], [0, 3]])
    picked = noise.select(index).dense()
    assert torch.equal(picked[0], noise.dense()[0, [4, 1]])
    assert torch.equal(picked[1], noise.dense()[1, [0, 3]])
    joined = noise.select(index).cat(noise)
    assert torch.equal(joined.dense(), torch.cat([picked, noise.dense()], dim=1))
    assert torch.equal(noise.first_step(), noise.dense()[:, :, 0])
    wrapped = HeldParams.wrap(noise.dense())
    assert torch.equal(wrapped.dense(), noise.dense())
    assert close(wrapped.dot(dmp.basis), noise.dot(dmp.basis))
    assert close(wrapped.square_norm(), noise.square_norm().expand_as(wrapped.square_norm()))


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("cls", [Reinforce, GPOMDP, ENAC])
def test_gradients_from_draws_equal_the_per_time_step_formulas(cls, mode):
    dmp, _ = draw(mode)
    learner = cls(
        dmp,
        dmp.fit_minimum_jerk().expand(2, -1, -1),
        rollouts=12,
        noise_std=2.0,
        exploration=mode,
        control_weight=1e-3,
    )
    ask = learner.ask(torch.Generator().manual_seed(2))
    q = dmp.rollout(ask.held_params).acceleration.square().sum(-1)
    immediate = learner.immediate_costs(ask.held_noise, q)
    assert close(immediate, learner.immediate_costs(ask.noise, q))
    compact = learner.gradient(ask.held_noise, immediate)
    dense = learner.gradient(HeldParams.wrap(ask.noise), immediate)  # per-time-step path
    assert close(compact, dense)
    if cls is GPOMDP:
        assert close(compact, learner.dense_gradient(ask.held_noise, immediate))
    assert close(learner.score(ask.held_noise), learner.scores(ask.held_noise).sum(2))


@pytest.mark.parametrize("mode", MODES)
def test_pi2_and_power_updates_equal_the_dense_formulas(mode):
    dmp, _ = draw(mode)
    theta = dmp.fit_minimum_jerk().expand(2, -1, -1)
    pi2 = PI2(dmp, theta, rollouts=6, noise_std=5.0, exploration=mode, control_weight=1e-3, reuse=2)
    gen = torch.Generator().manual_seed(3)
    for _ in range(2):  # the second update re-expresses the kept roll-outs
        ask = pi2.ask(gen)
        q = dmp.rollout(ask.held_params).acceleration.square().sum(-1)
        before = pi2.theta
        noise = (
            ask.held_noise
            if pi2._kept is None
            else pi2._kept[0].shift(-before[:, None]).cat(ask.held_noise)
        )
        qq = q if pi2._kept is None else torch.cat([pi2._kept[1], q], dim=1)
        delta = pi2._delta(noise, qq, pi2.immediate_costs(noise, qq))[0]
        # the per-time-step form of Table 2's δθ: time average of g_t Σ_k P_k c_t,k
        c = projection_coefficients(noise.dense(), dmp.basis)
        P = path_integral_weights(cost_to_go(pi2.projected_costs(c, qq)))
        per_step = (P[..., None] * c).sum(1)[..., None] * dmp.basis[:, None, :]
        # eq. 38's time average of the per-step updates
        assert close(delta, torch.einsum("tp,...tdp->...dp", time_weights(dmp.kernels), per_step))
        pi2.tell(ask, q)
        assert close(pi2.theta, before + delta)
    power = PoWER(
        dmp, theta, rollouts=6, noise_std=5.0, exploration=mode, log_reward=lambda q: -q / 1e4
    )
    ask = power.ask(gen)
    q = dmp.rollout(ask.held_params).acceleration.square().sum(-1)
    compact = power._delta(ask.held_noise, q, q)[0]
    assert close(compact, power._delta(HeldParams.wrap(ask.noise), q, q)[0])


def test_a_plain_callable_objective_gets_dense_parameters():
    dmp, _ = draw("active", dof=1)
    seen = []

    def objective(params):
        seen.append(params)
        return dmp.rollout(params).acceleration.square().sum(-1)

    learner = PI2(dmp, dmp.fit_minimum_jerk(), rollouts=4, noise_std=5.0)
    learner.update(objective, torch.Generator().manual_seed(0))
    assert isinstance(seen[0], torch.Tensor) and seen[0].shape == (1, 4, dmp.n_steps, 1, 10)


@pytest.mark.parametrize("per_step", [False, True])
def test_pi2_active_path_equals_the_general_one(per_step):
    # PI² computes its own sampler's active draws on [R, K, d, T] tensors; the same noise in
    # the general form (HeldParams.wrap of its dense values) must give the same costs and weights.
    dmp, _ = draw("active")
    std = torch.linspace(1.0, 3.0, 3, dtype=F64)
    if per_step:
        std = std.expand(dmp.n_steps, -1).clone()
        std[:10] = 0.0
    pi2 = PI2(dmp, dmp.fit_minimum_jerk().expand(2, -1, -1), rollouts=5, noise_std=std)
    pi2.control_weight = torch.tensor([1e-3, 0.0, 2e-3], dtype=F64)
    noise = pi2.ask(torch.Generator().manual_seed(4)).held_noise
    assert pi2._active_draws(noise) is not None
    general = HeldParams.wrap(noise.dense())
    assert pi2._active_draws(general) is None
    q = dmp.rollout(noise.shift(pi2.theta[:, None])).acceleration.square().sum(-1)
    assert close(pi2.immediate_costs(noise, q), pi2.immediate_costs(general, q))
    (c, P), (c_general, P_general) = pi2.probabilities(noise, q), pi2.probabilities(general, q)
    assert close(c, c_general) and close(P, P_general)
    assert close(pi2.mean_update(c, P)[0], pi2.mean_update(c_general, P_general)[0])
