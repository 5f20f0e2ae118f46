"""CMA-ES on test functions: evaluations of torchpi2's ``cmaes`` and of pycma, the reference
(``scripts/check_cmaes.py``).

The start is x₀ = 1 for the sphere and 0 for Rosenbrock, σ₀ = 0.5; a run counts the evaluations
until the best f of a population first reaches 1e-8 (:data:`TARGET`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.learners import LEARNERS

TARGET = 1e-8
"""The f a run must reach."""


def sphere(x: Tensor) -> Tensor:
    """f(x) = Σ x_i², ``[..., n] -> [...]``."""
    return x.square().sum(-1)


def rosenbrock(x: Tensor) -> Tensor:
    """f(x) = Σ 100 (x_{i+1} − x_i²)² + (1 − x_i)², ``[..., n] -> [...]``."""
    a, b = x[..., :-1], x[..., 1:]
    return (100 * (b - a.square()).square() + (1 - a).square()).sum(-1)


FUNCTIONS: dict[str, tuple[Callable[[Tensor], Tensor], float]] = {
    "sphere": (sphere, 1.0),
    "rosenbrock": (rosenbrock, 0.0),
}
"""name → (function, every coordinate of the start x₀)."""


def population(n: int) -> int:
    """The default population λ = 4 + ⌊3 ln n⌋ (pycma's and the tutorial's)."""
    return 4 + int(3 * math.log(n))


def torch_evaluations(
    name: str,
    n: int,
    runs: int = 10,
    seed: int = 0,
    max_evals: int = 100_000,
    active: bool = False,
    learner: str = "cmaes",
) -> np.ndarray:
    """Evaluations of a torchpi2 learner (``"cmaes"``, or ``"pycma"``, the wrapper of pycma;
    ``runs`` runs as one batch) until f ≤ 1e-8 (inf if not within ``max_evals``), ``[runs]``.
    θ is one DOF of ``n`` basis functions; the roll-out is one time step whose cost is
    f(θ + ε)."""
    fn, start = FUNCTIONS[name]
    dmp = DMP([0.0], [1.0], duration=0.01, dt=0.01, n_basis=n)
    theta = torch.full((runs, 1, n), start, dtype=torch.float64)
    lam = population(n)
    learner_cls = LEARNERS[learner]
    learner_ = learner_cls(dmp, theta, rollouts=lam, noise_std=0.5, active=active)
    gen = torch.Generator().manual_seed(seed)
    evals = np.full(runs, np.inf)
    while np.isinf(evals).any() and learner_.total_rollouts < max_evals:
        ask = learner_.ask(gen)
        f = fn(ask.params[:, :, 0, 0])  # [R, K]
        done = learner_.total_rollouts + lam
        hit = (f.min(1).values <= TARGET).numpy() & np.isinf(evals)
        evals[hit] = done
        learner_.tell(ask, f[..., None])
    return evals


def pycma_evaluations(
    name: str, n: int, seeds: int = 10, active: bool = False, max_evals: int = 100_000
) -> np.ndarray:
    """Evaluations of pycma until f ≤ 1e-8 (inf if it stops before), one per seed 1…seeds."""
    import cma

    fn, start = FUNCTIONS[name]
    evals = np.full(seeds, np.inf)
    for s in range(seeds):
        options = {
            "seed": s + 1,
            "ftarget": TARGET,
            "maxfevals": max_evals,
            "verbose": -9,
            "CMA_active": active,
            "tolfun": 0,
            "tolfunhist": 0,
            "tolx": 0,
        }
        es = cma.CMAEvolutionStrategy(n * [start], 0.5, options)
        while not es.stop():
            xs = es.ask()
            fs = fn(torch.as_tensor(np.array(xs))).tolist()
            es.tell(xs, fs)
            if min(fs) <= TARGET:
                evals[s] = es.countevals
                break
    return evals


def cell(evals: np.ndarray) -> str:
    """``"median (min–max)"`` of the finite evaluations ("—" if none)."""
    ok = evals[np.isfinite(evals)]
    if ok.size == 0:
        return "—"
    return f"{np.median(evals):.0f} ({ok.min():.0f}–{ok.max():.0f})"
