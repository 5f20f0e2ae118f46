"""CMA-ES on the flattened θ (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP, HeldParams
from torchpi2.learners.base import Exploration, Learner
from torchpi2.learners.covariance import (
    INITIAL_STD,
    check_adaptive,
    gaussian,
    spectrum_metrics,
    weighted_covariance,
)

MAX_CONDITION = 1e14
"""Largest condition number of C used for sampling (pycma's ``tolconditioncov``): smaller
eigenvalues are raised to this bound, e.g. where the cost ignores some directions of θ."""
STATE = ("sigma", "C", "B", "D", "p_sigma", "p_c")


class CMAES(Learner):
    """CMA-ES with cumulative step-size adaptation, rank-one and rank-μ covariance updates
    (the tutorial's Table 1 with positive recombination weights), batched over runs.

    The search space is θ flattened to n = d·p; the population λ is the roll-outs per update K,
    the μ = ⌊λ/2⌋ best by total cost J are recombined with w_i ∝ ln((λ + 1)/2) − ln i. The search
    distribution is N(θ, σ² C), σ₀ = the largest ``noise_std`` and C₀ diagonal with the ratio of
    each DOF's std to σ₀ squared (I for one std). Each sample is held for the whole roll-out. The
    eigendecomposition C = B D² Bᵀ used for sampling is refreshed lazily, every
    1 / (10 n (c₁ + c_μ)) updates, as in the tutorial's code, and its condition number is kept
    at most :data:`MAX_CONDITION`. On-policy: no roll-out reuse.
    """

    name: ClassVar[str] = "cmaes"
    min_rollouts: ClassVar[int] = 4
    supports_reuse: ClassVar[bool] = False
    default_exploration: ClassVar[str] = "constant"
    default_noise_std: ClassVar[float | None] = INITIAL_STD

    def __init__(self, dmp: DMP, theta: Tensor, **kwargs: Any) -> None:
        super().__init__(dmp, theta, **check_adaptive(self.name, kwargs))
        if self.noise_std.dim() == 2:
            raise ValueError(
                "cmaes samples θ from one N(θ, σ² C) per roll-out; it takes a std per DOF, not a "
                "per-step std [T, d] (this task's exploration window)"
            )
        n, lam = dmp.dof * dmp.n_basis, self.rollouts
        self.mu = lam // 2
        w = math.log((lam + 1) / 2) - torch.arange(1, self.mu + 1, dtype=dmp.dtype).log()
        self.weights = (w / w.sum()).to(dmp.device)  # [μ]
        mueff = float(1 / self.weights.square().sum())
        self.c_sigma = (mueff + 2) / (n + mueff + 5)
        self.d_sigma = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + self.c_sigma
        self.c_c = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
        self.c_1 = 2 / ((n + 1.3) ** 2 + mueff)
        self.c_mu = min(1 - self.c_1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
        self.chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n**2))  # E‖N(0, I)‖
        self.path_sigma_scale = math.sqrt(self.c_sigma * (2 - self.c_sigma) * mueff)
        self.path_c_scale = math.sqrt(self.c_c * (2 - self.c_c) * mueff)
        self.eigen_gap = 1 / (10 * n * (self.c_1 + self.c_mu))
        kw = {"dtype": dmp.dtype, "device": dmp.device}
        r = self.runs
        sigma = self.noise_std.max()
        self.sigma = sigma.expand(r).clone()  # [R]
        self.D = (self.noise_std / sigma).repeat_interleave(dmp.n_basis).expand(r, n).clone()
        self.B = torch.eye(n, **kw).expand(r, n, n).clone()  # [R, n, n]
        self.C = torch.diag_embed(self.D.square())  # [R, n, n]
        self.p_sigma = torch.zeros(r, n, **kw)
        self.p_c = torch.zeros(r, n, **kw)
        self.eigen_at = 0

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        del dmp
        return self.min_rollouts, (
            " (μ = ⌊K/2⌋ ≥ 2 parents for the recombination and the rank-μ update)"
        )

    def current_std(self) -> Tensor:
        """``[d]`` root mean variance σ² diag(C) of each DOF, averaged over runs."""
        var = self.sigma[:, None].square() * torch.diagonal(self.C, dim1=-2, dim2=-1)
        return var.reshape(self.runs, self.dmp.dof, -1).mean(-1).sqrt().mean(0)

    def ask(self, generator: torch.Generator) -> Exploration:
        """λ samples ε = σ B D z per run, the same at every time step."""
        eps = gaussian(self.B * self.D[:, None, :], self.rollouts, generator)  # [R, K, n]
        eps = eps * self.sigma[:, None, None]
        eps = eps.reshape(self.runs, self.rollouts, self.dmp.dof, self.dmp.n_basis)
        noise = HeldParams(eps, None, self.sampler.segment, self.sampler.mask)  # held in time
        return Exploration(noise.shift(self.theta[:, None]), noise)

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        r, n = self.runs, self.C.shape[-1]
        best = immediate.sum(-1).argsort(dim=1)[:, : self.mu]  # [R, μ]
        y = noise.first_step().reshape(r, -1, n) / self.sigma[:, None, None]  # [R, K, n]
        y = y.gather(1, best[..., None].expand(-1, -1, n))  # [R, μ, n], best first
        y_w = self.weights @ y  # [R, n]
        whitened = self.B @ ((self.B.mT @ y_w[..., None])[..., 0] / self.D)[..., None]
        p_sigma = (1 - self.c_sigma) * self.p_sigma + self.path_sigma_scale * whitened[..., 0]
        norm = p_sigma.norm(dim=-1)  # [R]
        decay = math.sqrt(1 - (1 - self.c_sigma) ** (2 * (self.updates + 1)))
        h_sigma = (norm / decay < (1.4 + 2 / (n + 1)) * self.chi_n).to(y.dtype)  # [R]
        p_c = (1 - self.c_c) * self.p_c + (h_sigma * self.path_c_scale)[:, None] * y_w
        lost = (1 - h_sigma) * self.c_c * (2 - self.c_c)  # [R]
        keep = (1 + self.c_1 * lost - self.c_1 - self.c_mu)[:, None, None]
        C = weighted_covariance(y, self.weights.expand(r, -1)).mul_(self.c_mu)  # rank μ
        C.baddbmm_(p_c[:, :, None], p_c[:, None, :], alpha=self.c_1)  # rank one
        C.addcmul_(keep, self.C)
        delta = (self.sigma[:, None] * y_w).reshape(self.theta.shape)
        self.sigma = self.sigma * torch.exp(self.c_sigma / self.d_sigma * (norm / self.chi_n - 1))
        self.C, self.p_sigma, self.p_c = C, p_sigma, p_c
        if self.updates + 1 - self.eigen_at > self.eigen_gap:
            values, self.B = torch.linalg.eigh(self.C)  # uses the lower triangle
            floor = values[:, -1:] / MAX_CONDITION
            self.D = torch.maximum(values, floor).sqrt()
            self.eigen_at = self.updates + 1
        metrics = spectrum_metrics((self.sigma[:, None] * self.D).square())
        metrics["learner/step_size"] = float(self.sigma.mean())
        return delta, metrics

    def hparams(self) -> dict[str, float | int | str]:
        return {**super().hparams(), "mu": self.mu}

    def _extra_state(self) -> dict[str, Any]:
        state: dict[str, Any] = {k: getattr(self, k).clone() for k in STATE}
        state["eigen_at"] = self.eigen_at
        return state

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        loaded = {k: torch.as_tensor(state[k]).to(self.C) for k in STATE}
        for key, value in loaded.items():
            if value.shape != getattr(self, key).shape:
                raise ValueError(
                    f"checkpoint {key} is {list(value.shape)}, learner has "
                    f"{list(getattr(self, key).shape)}"
                )
        for key, value in loaded.items():
            setattr(self, key, value)
        self.eigen_at = int(state["eigen_at"])
