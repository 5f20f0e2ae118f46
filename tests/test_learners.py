"""The comparison learners: gradient estimators, eNAC and PoWER specifics, and what all share."""

import pytest
import torch

from torchpi2 import Reach, ViaPoint
from torchpi2.dmp import DMP
from torchpi2.jobs import TrainConfig, TrainingError, build, fill_defaults
from torchpi2.learners import ENAC, EXPLORING, GPOMDP, LEARNERS, PoWER, Reinforce
from torchpi2.learners.noise import NoiseSampler

F64 = torch.float64


def quadratic_problem():
    """1-DOF DMP; cost q_t = 100 (y_t - 0.6)² at every step, so J is quadratic in θ.

    Returns the DMP, θ ``[1, 1, p]``, the objective, and the exact gradient of J with respect to
    time-varying parameters θ_t, ``[1, T, 1, p]`` (sum it over t for ∇_θ J).
    """
    dmp = DMP([0.0], [1.0])
    theta = dmp.fit_minimum_jerk()[None]

    def objective(params):
        return 100.0 * (dmp.rollout(params).position[..., 0] - 0.6).square()

    per_step = theta[:, None].expand(1, dmp.n_steps, 1, dmp.n_basis).clone().requires_grad_(True)
    objective(per_step[:, None]).sum().backward()
    return dmp, theta, objective, per_step.grad


@pytest.mark.parametrize("cls", [Reinforce, GPOMDP])
def test_gradient_estimators_match_the_analytic_gradient(cls):
    # E[J(θ + ε)] = J(θ) + const for quadratic J, so the expected estimate is exact.
    # With noise on all basis functions held for the roll-out it is ∇_θ J; with noise on the most
    # active basis function it is the gradient along that exploration: for each basis function,
    # Σ over the steps where it is explored of ∂J/∂θ_t. 20000 roll-outs per estimate; measured
    # relative errors 3.1 % (REINFORCE, and GPOMDP with one draw per roll-out, where the two
    # coincide) and 0.3 % (GPOMDP, noise on the most active basis function).
    dmp, theta, objective, per_step = quadratic_problem()
    for mode in ("constant", "active"):
        learner = cls(
            dmp, theta, rollouts=20000, noise_std=5.0, learning_rate=1.0, exploration=mode
        )
        exact = (per_step * learner.sampler.mask[:, None, :]).sum(1)
        ask = learner.ask(torch.Generator().manual_seed(0))
        estimate = learner.gradient(ask.held_noise, objective(ask.params))
        rel = (estimate - exact).norm() / exact.norm()
        assert rel < 0.05, f"{mode}: relative error {rel:.3f}"
    assert (exact - per_step.sum(1)).norm() > 0.1 * exact.norm()  # the two really differ


def test_gpomdp_has_lower_variance_than_reinforce():
    dmp, theta, objective, per_step = quadratic_problem()
    exact = (per_step * NoiseSampler(dmp).mask[:, None, :]).sum(1)
    errors = {}
    for cls in (Reinforce, GPOMDP):
        learner = cls(dmp, theta, rollouts=50, noise_std=5.0, learning_rate=1.0)
        gen = torch.Generator().manual_seed(1)
        errs = []
        for _ in range(40):
            ask = learner.ask(gen)
            errs.append(
                float((learner.gradient(ask.held_noise, objective(ask.params)) - exact).norm())
            )
        errors[cls.name] = sum(errs) / len(errs)
    assert errors["gpomdp"] < errors["reinforce"]


def test_enac_natural_gradient_is_sigma_squared_times_the_gradient():
    # With one held draw per basis function and roll-out, the Fisher matrix of the exploration is
    # I / σ², so the natural gradient is σ² ∇J.
    dmp, theta, objective, per_step = quadratic_problem()
    exact, sigma = per_step.sum(1), 5.0
    for fisher in ("block", "full"):
        learner = ENAC(
            dmp,
            theta,
            rollouts=20000,
            noise_std=sigma,
            learning_rate=1.0,
            fisher=fisher,
            exploration="constant",
        )
        ask = learner.ask(torch.Generator().manual_seed(2))
        g = learner.gradient(ask.held_noise, objective(ask.params))
        assert (g - sigma**2 * exact).norm() / (sigma**2 * exact).norm() < 0.05


def test_enac_needs_enough_rollouts():
    dmp = DMP([0.0, 0.0], [1.0, 1.0])
    theta = dmp.fit_minimum_jerk()
    with pytest.raises(
        ValueError,
        match=r"enac needs at least 11 roll-outs per update "
        r"\(per-DOF Fisher matrix: p \+ 1 = 11 unknowns\), got 10",
    ):
        ENAC(dmp, theta, rollouts=10, noise_std=1.0, learning_rate=1.0)
    with pytest.raises(
        ValueError, match=r"needs at least 21 roll-outs .*full Fisher matrix: d·p \+ 1 = 21"
    ):
        ENAC(dmp, theta, rollouts=15, noise_std=1.0, learning_rate=1.0, fisher="full")
    ENAC(dmp, theta, rollouts=11, noise_std=1.0, learning_rate=1.0)


def test_enac_too_few_rollouts_through_train_is_one_clear_error():
    with pytest.raises(TrainingError, match="enac needs at least 11 roll-outs per update"):
        build(TrainConfig(task="reach", learner="enac", rollouts=2))


def test_power_refuses_a_task_without_probability_like_reward():
    task = Reach()
    with pytest.raises(
        ValueError, match="power needs a task whose reward behaves like an improper probability"
    ):
        PoWER(
            task.dmp, task.initial_theta(), rollouts=15, noise_std=10.0, log_reward=task.log_reward
        )
    with pytest.raises(TrainingError, match=r"'power' needs a task .* 'reach' defines none"):
        build(TrainConfig(task="reach", learner="power"))


def test_power_update_is_invariant_to_the_reward_scale():
    task = ViaPoint()
    theta = task.initial_theta()
    a = PoWER(task.dmp, theta, rollouts=8, noise_std=10.0, log_reward=task.log_reward)
    b = PoWER(
        task.dmp, theta, rollouts=8, noise_std=10.0, log_reward=lambda q: task.log_reward(q) + 123.0
    )
    ask = a.ask(torch.Generator().manual_seed(0))
    q = task(ask.params)
    a.tell(ask, q)
    b.tell(ask, q)
    assert torch.allclose(a.theta, b.theta, rtol=1e-12, atol=1e-9)


def test_gradient_learners_refuse_reuse():
    task = ViaPoint()
    with pytest.raises(ValueError, match="reinforce does not support roll-out reuse"):
        Reinforce(
            task.dmp, task.initial_theta(), rollouts=15, noise_std=1.0, learning_rate=1.0, reuse=3
        )


def make(name, task, runs=3, seed=0, **overrides):
    job = build(TrainConfig(task=task, learner=name, runs=runs, seed=seed, **overrides))
    return job.learner, job.task, job.generator


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_every_learner_cuts_the_viapoint_cost_within_its_budget(name):
    # Tuned defaults (torchpi2/defaults.py), 3 seeded runs, 100 updates × 15 roll-outs.
    learner, task, gen = make(name, "viapoint")
    costs = learner.learn(task, 100, gen).costs
    assert bool((costs[-1] < costs[0] / 100).all()), costs[-1]


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_every_learner_is_deterministic_and_round_trips_its_state(name):
    a, task, gen_a = make(name, "viapoint", seed=5)
    b, _, gen_b = make(name, "viapoint", seed=5)
    for _ in range(3):
        a.update(task, gen_a)
        b.update(task, gen_b)
    assert torch.equal(a.theta, b.theta)
    c, _, gen_c = make(name, "viapoint", seed=77)
    c.load_state_dict(a.state_dict())
    gen_c.set_state(gen_a.get_state())
    for _ in range(2):
        a.update(task, gen_a)
        c.update(task, gen_c)
    assert torch.equal(a.theta, c.theta)
    assert a.updates == c.updates == 5


@pytest.mark.parametrize("name", sorted(EXPLORING))
def test_runs_in_a_batch_are_independent_searches(name):
    # Changing run 1's costs changes run 1's update and nothing else, bit for bit (backprop has
    # no ask/tell: its version is in test_backprop.py).
    a, task, gen = make(name, "viapoint", seed=3)
    b, _, _ = make(name, "viapoint", seed=3)
    candidates = a.ask(gen)
    q = task(candidates.params)  # [3, K, T]
    changed = q.clone()
    changed[1] *= torch.linspace(0.5, 2.0, q.shape[1], dtype=q.dtype)[:, None]
    a.tell(candidates, q)
    b.tell(candidates, changed)
    assert torch.equal(a.theta[[0, 2]], b.theta[[0, 2]])
    assert not torch.equal(a.theta[1], b.theta[1])


def test_learning_rate_flag_rejected_for_pi2():
    with pytest.raises(TrainingError, match="learner 'pi2' does not take --learning-rate"):
        fill_defaults(TrainConfig(learner="pi2", learning_rate=0.1))
