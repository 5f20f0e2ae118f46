"""PI²-CMA, PI^BB, CMA-ES and pycma: the shared covariance machinery, the reference checks,
learning."""

import math

import pytest
import torch
from conftest import run_train

from torchpi2 import Reach, ViaPoint
from torchpi2.dmp import DMP
from torchpi2.jobs import TrainConfig, build
from torchpi2.learners import ADAPTIVE, CMAES, PI2, PI2CMA, PIBB, PyCMA
from torchpi2.learners.covariance import INITIAL_STD, bound_eigenvalues, weighted_covariance
from torchpi2.learners.pi2 import path_integral_weights
from torchpi2.study.cmaes_check import torch_evaluations


def make(name, task, runs=5, seed=0, **overrides):
    job = build(TrainConfig(task=task, learner=name, runs=runs, seed=seed, **overrides))
    return job.learner, job.task, job.generator


# ------------------------------------------------------------------ covariance machinery


def test_weighted_covariance_and_eigenvalue_bounds():
    eps = torch.tensor([[1.0, 2.0], [3.0, -1.0], [0.0, 5.0]], dtype=torch.float64)
    w = torch.tensor([0.5, 0.3, 0.2], dtype=torch.float64)
    expected = sum(wk * torch.outer(e, e) for wk, e in zip(w, eps, strict=True))
    assert torch.allclose(weighted_covariance(eps, w), expected)
    one_hot = weighted_covariance(eps, torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64))
    assert torch.allclose(one_hot, torch.outer(eps[1], eps[1]))
    cov = torch.diag(torch.tensor([1e-6, 4.0, 100.0], dtype=torch.float64))
    lo, hi = torch.tensor(0.01, dtype=torch.float64), torch.tensor(25.0, dtype=torch.float64)
    bounded, factor, values = bound_eigenvalues(cov, lo, hi)
    assert torch.allclose(values, torch.tensor([0.01, 4.0, 25.0], dtype=torch.float64))
    assert torch.allclose(factor @ factor.T, bounded)
    # Stulp's lower_relative: no eigenvalue below 0.1 × the largest (after the cap), no cap.
    _, _, values = bound_eigenvalues(cov, relative=0.1)
    assert torch.allclose(values, torch.tensor([10.0, 10.0, 100.0], dtype=torch.float64))
    _, _, values = bound_eigenvalues(cov, lo, hi, relative=0.1)
    assert torch.allclose(values, torch.tensor([2.5, 4.0, 25.0], dtype=torch.float64))
    # A blend that is not PSD has its negative eigenvalue raised to the floor.
    indefinite = torch.tensor([[1.0, 2.0], [2.0, 1.0]], dtype=torch.float64)
    _, _, values = bound_eigenvalues(indefinite, relative=0.01)
    assert torch.allclose(values, torch.tensor([0.03, 3.0], dtype=torch.float64))


def test_exploration_is_held_and_drawn_from_the_covariance():
    task = ViaPoint()
    learner = PIBB(task.dmp, task.initial_theta(), rollouts=8000, noise_std=10.0)
    # A correlated covariance for the one DOF: the draws must reproduce it.
    a = torch.randn(10, 10, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    cov = a @ a.T + torch.eye(10, dtype=torch.float64)
    learner.covariance, learner.factor, learner.variances = bound_eigenvalues(cov[None, None])
    ask = learner.ask(torch.Generator().manual_seed(0))
    assert ask.noise.shape == (1, 8000, task.dmp.n_steps, 1, 10)
    assert torch.equal(ask.noise[:, :, 0], ask.noise[:, :, -1])  # held for the roll-out
    eps = ask.noise[0, :, 0, 0]
    empirical = eps.T @ eps / eps.shape[0]
    assert (empirical - cov).norm() / cov.norm() < 0.05


def test_pibb_update_by_hand():
    task = Reach()
    learner = PIBB(task.dmp, task.initial_theta(), rollouts=4, noise_std=20.0)
    ask = learner.ask(torch.Generator().manual_seed(1))
    q = task(ask.params)
    totals = q.sum(-1)  # no control weight given: J = Σ_t q_t
    P = path_integral_weights(totals[..., None])[..., 0]
    eps = ask.noise[:, :, 0]
    expected_theta = learner.theta + (P[..., None, None] * eps).sum(1)
    sigma = learner.covariance.clone()
    estimate = torch.einsum("rk,rkdi,rkdj->rdij", P, eps, eps)
    learner.tell(ask, q)
    assert torch.allclose(learner.theta, expected_theta, rtol=1e-12, atol=1e-9)
    # λ = 1 (the published rate): Σ is the estimate, its eigenvalues ≥ 0.01 × the largest.
    values, vectors = torch.linalg.eigh(estimate)
    values = values.clamp_min(0.01 * values[..., -1:])
    bounded = vectors @ torch.diag_embed(values) @ vectors.mT
    assert torch.allclose(learner.covariance, bounded, rtol=1e-10, atol=1e-8)
    assert not torch.allclose(learner.covariance, sigma)


def test_pibb_covariance_decay_is_dmpbbo_updater_covar_decay():
    task = Reach()
    learner = PIBB(task.dmp, task.initial_theta(), rollouts=4, noise_std=20.0, covariance_decay=0.9)
    sigma = learner.covariance.clone()
    for _ in range(3):
        learner.update(task, torch.Generator().manual_seed(1))
    assert torch.allclose(learner.covariance, 0.9**6 * sigma)
    assert torch.allclose(learner.current_std(), torch.tensor([20.0 * 0.9**3], dtype=sigma.dtype))


def test_pi2cma_stulp2012_averages_theta_and_sigma_over_time_by_n_minus_i():
    # Table 1 of Stulp & Sigaud 2012 by hand: P per time step from the cost-to-go, then
    # θ_new = Σ_i (N − i) Σ_k P_k,i (θ + ε_k) / Σ_i (N − i), Σ_new likewise from ε_k ε_kᵀ.
    task = Reach()
    theta = task.initial_theta()
    learner = PI2CMA(
        task.dmp, theta, rollouts=6, noise_std=20.0, control_weight=task.control_weight
    )
    ask = learner.ask(torch.Generator().manual_seed(2))
    q = task(ask.params)
    r = learner.immediate_costs(ask.held_noise, q)  # [1, K, T]
    S = r.flip(-1).cumsum(-1).flip(-1)
    P = path_integral_weights(S)  # [1, K, N]
    n = P.shape[-1]
    eps = ask.noise[:, :, 0]  # [1, K, d, p]
    theta_i = torch.einsum("rki,rkdp->ridp", P, learner.theta[:, None] + eps)
    sigma_i = torch.einsum("rki,rkdp,rkdq->ridpq", P, eps, eps)
    weight = torch.arange(n, 0, -1, dtype=P.dtype)
    expected_theta = torch.einsum("i,ridp->rdp", weight, theta_i) / weight.sum()
    expected_sigma = torch.einsum("i,ridpq->rdpq", weight, sigma_i) / weight.sum()
    learner.tell(ask, q)
    assert torch.allclose(learner.theta, expected_theta, rtol=1e-12, atol=1e-9)
    values, vectors = torch.linalg.eigh(expected_sigma)
    values = values.clamp_min(0.01 * values[..., -1:])
    assert torch.allclose(
        learner.covariance, vectors @ torch.diag_embed(values) @ vectors.mT, rtol=1e-9, atol=1e-8
    )


@pytest.mark.parametrize("reuse", [0, 5])
def test_pi2cma_with_frozen_covariance_equals_pi2_with_constant_exploration(reuse):
    task = Reach()  # has a control cost, so the projected costs matter
    theta = task.initial_theta()
    common = {
        "rollouts": 15,
        "noise_std": 20.0,
        "control_weight": task.control_weight,
        "reuse": reuse,
    }
    pi2 = PI2(task.dmp, theta, exploration="constant", **common)
    frozen = PI2CMA(task.dmp, theta, covariance_learning_rate=0.0, variant="pi2", **common)
    gen_a, gen_b = torch.Generator().manual_seed(4), torch.Generator().manual_seed(4)
    for _ in range(8):
        pi2.update(task, gen_a)
        frozen.update(task, gen_b)
    assert torch.allclose(pi2.theta, frozen.theta, rtol=1e-12, atol=1e-10)
    assert float((pi2.theta - theta).abs().max()) > 1.0  # both really learned
    adapted = PI2CMA(task.dmp, theta, variant="pi2", **common)
    adapted.learn(task, 8, torch.Generator().manual_seed(4))
    assert not torch.allclose(adapted.theta, pi2.theta)


# ------------------------------------------------------------------ against pycma


@pytest.mark.parametrize("function", ["sphere", "rosenbrock"])
def test_cmaes_needs_as_many_evaluations_as_the_pycma_learner(function):
    # Both with their defaults (active CMA), 10-D, same start, step size and population, 4
    # seeded runs each until f ≤ 1e-8; measured ratios 0.98 (sphere) and 0.98 (Rosenbrock).
    pytest.importorskip("cma")
    ours = torch_evaluations(function, 10, runs=4, max_evals=20_000, active=True)
    reference = torch_evaluations(
        function, 10, runs=4, max_evals=20_000, active=True, learner="pycma"
    )
    ratio = float(torch.tensor(ours).median() / torch.tensor(reference).median())
    assert math.isfinite(ratio) and 0.9 <= ratio <= 1.1, (ours, reference)


# ------------------------------------------------------------------ learning


@pytest.mark.parametrize("name", ADAPTIVE)
def test_viapoint_cost_falls_100x_within_10_updates(name):
    # Defaults (initial std 300 for every task), 5 runs: measured 4-5 updates for the mean.
    learner, task, gen = make(name, "viapoint")
    costs = learner.learn(task, 10, gen).costs
    assert float(costs[-1].mean()) < float(costs[0].mean()) / 100, costs[-1]


@pytest.mark.parametrize("name", ADAPTIVE)
def test_arm_10_cost_falls_100x_within_25_updates(name):
    # The fastest tuned gradient learner needs 21 updates (315 roll-outs) on the 10-DOF arm.
    learner, task, gen = make(name, "arm", task_options={"dof": 10})
    costs = learner.learn(task, 25, gen).costs
    assert float(costs[-1].mean()) < float(costs[0].mean()) / 100, costs[-1]


@pytest.mark.parametrize("name", ADAPTIVE)
def test_exploration_adapts_and_is_logged(name):
    learner, task, gen = make(name, "viapoint", runs=2)
    first = learner.update(task, gen)
    for key in ("learner/std_max", "learner/std_min", "learner/condition"):
        assert math.isfinite(first[key]) and first[key] > 0, key
    for _ in range(30):
        metrics = learner.update(task, gen)
    assert metrics["learner/std_min"] < 0.5 * INITIAL_STD
    assert metrics["learner/condition"] > 5
    assert metrics["charts/noise_std"] < first["charts/noise_std"]


@pytest.mark.parametrize("name", ADAPTIVE)
def test_state_dict_round_trip_continues_identically(name):
    a, task, gen_a = make(name, "reach", runs=2, seed=3)
    a.learn(task, 4, gen_a)
    state, gen_state = a.state_dict(), gen_a.get_state()
    b, _, gen_b = make(name, "reach", runs=2, seed=99)
    b.load_state_dict(state)
    gen_b.set_state(gen_state)
    a.learn(task, 3, gen_a)
    b.learn(task, 3, gen_b)
    assert torch.equal(a.theta, b.theta)
    if name == "pycma":
        assert all(
            (x.sigma, x.countiter) == (y.sigma, y.countiter)
            for x, y in zip(a.strategies, b.strategies, strict=True)
        )
    else:
        extra = "covariance" if name != "cmaes" else "C"
        assert torch.equal(getattr(a, extra), getattr(b, extra))


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("cls", [PI2CMA, PIBB, CMAES, PyCMA])
def test_bad_input_is_a_clear_error(cls):
    if cls is PyCMA:
        pytest.importorskip("cma")
    task = ViaPoint()
    theta = task.initial_theta()
    with pytest.raises(ValueError, match="noise std must be positive"):
        cls(task.dmp, theta, noise_std=0.0)
    with pytest.raises(ValueError, match="noise std must be positive"):
        cls(task.dmp, theta, noise_std=-5.0)
    needed = 4 if cls in (CMAES, PyCMA) else 3
    with pytest.raises(ValueError, match=f"needs at least {needed} roll-outs per update"):
        cls(task.dmp, theta, rollouts=needed - 1)
    with pytest.raises(ValueError, match="exploration 'constant'"):
        cls(task.dmp, theta, exploration="active")
    with pytest.raises(ValueError, match="cannot be annealed"):
        cls(task.dmp, theta, anneal_updates=10)
    assert cls(task.dmp, theta).noise_std.item() == INITIAL_STD


def test_bad_covariance_options_and_reuse():
    task = ViaPoint()
    theta = task.initial_theta()
    with pytest.raises(ValueError, match="covariance learning rate must be in"):
        PIBB(task.dmp, theta, covariance_learning_rate=1.5)
    with pytest.raises(ValueError, match="min std fraction must be in"):
        PI2CMA(task.dmp, theta, min_std_fraction=0.0)
    with pytest.raises(ValueError, match="max std fraction must be at least 1"):
        PI2CMA(task.dmp, theta, max_std_fraction=0.5)
    with pytest.raises(ValueError, match="relative floor must be in"):
        PIBB(task.dmp, theta, relative_floor=2.0)
    with pytest.raises(ValueError, match="covariance decay must be in"):
        PIBB(task.dmp, theta, covariance_decay=1.0)
    with pytest.raises(ValueError, match="unknown pi2cma variant 'paper'"):
        PI2CMA(task.dmp, theta, variant="paper")
    with pytest.raises(ValueError, match="unknown cmaes population"):
        CMAES(task.dmp, theta, population="big")
    with pytest.raises(ValueError, match="cmaes does not support roll-out reuse"):
        CMAES(task.dmp, theta, reuse=3)
    assert CMAES(task.dmp, theta, population="hansen").rollouts == 10  # 4 + ⌊3 ln 10⌋


def test_train_cli_runs_and_refuses_too_few_rollouts(tmp_path):
    ok = run_train(
        "--learner", "pibb", "--updates", "3", "--logdir", str(tmp_path), "--no-progress"
    )
    assert ok.returncode == 0, ok.stderr
    assert "pibb on viapoint" in ok.stdout
    bad = run_train("--learner", "cmaes", "--rollouts", "3", "--logdir", str(tmp_path))
    assert bad.returncode == 1
    assert bad.stderr.strip().splitlines() == [
        "error: learner 'cmaes': cmaes needs at least 4 roll-outs per update (μ = ⌊K/2⌋ ≥ 2 "
        "parents for the recombination and the rank-μ update), got 3"
    ]
    bad = run_train("--learner", "pi2cma", "--exploration", "active", "--logdir", str(tmp_path))
    assert bad.returncode == 1 and "exploration 'constant'" in bad.stderr


@pytest.mark.parametrize("cls", [PIBB, CMAES, PyCMA])
def test_per_step_std_starts_each_dof_at_its_largest(cls):
    # A task exploring only in a window gives a per-step std [T, d] (the dog): one draw per
    # roll-out cannot follow it, so each DOF starts at its largest std; a zero DOF stays still
    # (CMA-ES and pycma leave it out of their search space).
    if cls is PyCMA:
        pytest.importorskip("cma")
    dmp = DMP([0.0, 0.0], [1.0, 1.0])
    std = torch.zeros(dmp.n_steps, 2, dtype=torch.float64)
    std[10:20, 0] = 50.0
    theta = dmp.fit_minimum_jerk()
    learner = cls(dmp, theta, noise_std=std)
    assert learner.noise_std.tolist() == [50.0, 0.0]
    gen = torch.Generator().manual_seed(0)
    ask = learner.ask(gen)
    assert bool((ask.noise[..., 1, :] == 0).all()) and bool(ask.noise[..., 0, :].abs().gt(0).all())
    spread = ask.noise[0, :, 0, 0].std(0)  # [p] over the roll-outs
    assert bool((spread > 10).all()) and bool((spread < 120).all()), spread
    for _ in range(3):
        learner.tell(ask, (ask.params[..., 0, :] - 5.0).square().sum(-1))
        ask = learner.ask(gen)
        assert bool(torch.isfinite(ask.params).all())
    assert torch.equal(learner.theta[:, 1], theta[1].expand_as(learner.theta[:, 1]))
    assert not torch.equal(learner.theta[:, 0], theta[0].expand_as(learner.theta[:, 0]))
    std = learner.current_std()
    assert bool(torch.isfinite(std).all()) and float(std[1]) == 0.0 and float(std[0]) > 0


# ------------------------------------------------------------------ bounds: growing exploration


class FarQuadratic:
    """q = |θ + ε − θ*|² at the last step, θ* = 100 on every basis function: from θ = 0 and
    σ₀ = 0.1, the optimum is 3000 σ₀ away, so exploration must grow to get there."""

    def __call__(self, params):
        q = torch.zeros(params.shape[:3], dtype=params.dtype)
        q[..., -1] = (params[:, :, -1, 0] - 100.0).square().sum(-1)
        return q


@pytest.mark.parametrize("name", ADAPTIVE)
def test_exploration_grows_from_a_too_small_initial_std(name):
    if name == "pycma":
        pytest.importorskip("cma")
    from torchpi2.learners import LEARNERS

    dmp = DMP([0.0], [1.0], n_basis=5)
    theta = torch.zeros(3, 1, 5, dtype=torch.float64)
    learner = LEARNERS[name](dmp, theta, rollouts=10, noise_std=0.1)
    task, gen = FarQuadratic(), torch.Generator().manual_seed(0)
    history = learner.learn(task, 30, gen)
    assert float(learner.current_std().max()) > 10 * 0.1, learner.current_std()
    more = {"cmaes": 30, "pycma": 30}.get(name, 120)  # measured: 1e-4 of the start after 60
    learner.learn(task, more, gen, history=history)  # then it shrinks again, near θ*
    assert float(history.costs[-1].max()) < 0.01 * float(history.costs[0].min())


@pytest.mark.parametrize("name", ["pi2cma", "pibb"])
def test_the_old_cap_kept_exploration_from_growing(name):
    # The bounds before: std in [0.01 σ₀, σ₀], λ = 0.5 (now options): stuck near the start.
    from torchpi2.learners import LEARNERS

    dmp = DMP([0.0], [1.0], n_basis=5)
    theta = torch.zeros(3, 1, 5, dtype=torch.float64)
    old = {"covariance_learning_rate": 0.5, "min_std_fraction": 0.01, "max_std_fraction": 1.0}
    learner = LEARNERS[name](dmp, theta, rollouts=10, noise_std=0.1, relative_floor=0.0, **old)
    task = FarQuadratic()
    history = learner.learn(task, 150, torch.Generator().manual_seed(0))
    assert float(learner.current_std().max()) <= 0.1 + 1e-12
    assert float(history.costs[-1].min()) > 0.5 * float(history.costs[0].max())


# ------------------------------------------------------------------ the protocol's knobs


def test_protocol_grid_of_the_covariance_constants_reaches_the_learner():
    from torchpi2 import protocol

    settings = protocol.grid("pi2cma", 15)
    assert len(settings) == 18 and len(set(settings)) == 18
    assert {s.noise_std for s in settings} == {INITIAL_STD}
    assert protocol.grid("cmaes", 15) == [protocol.Setting(INITIAL_STD)]  # no such constants
    chosen = next(s for s in settings if dict(s.options)["covariance_learning_rate"] == 0.2)
    config = protocol.config("pi2cma", "viapoint", chosen, protocol.budget_for("viapoint"), 2, 0)
    learner = build(config).learner
    assert learner.covariance_learning_rate == 0.2
    assert protocol.row(chosen, protocol.budget_for("viapoint"))["learner"] == dict(chosen.options)
    # The tuned row of the via-point task (relative floor 0) reaches train.py's job; the
    # published constants everywhere else.
    assert make("pi2cma", "viapoint", runs=1)[0].relative_floor == 0.0
    assert make("pi2cma", "arm", runs=1, task_options={"dof": 2})[0].relative_floor == 0.01
