"""CMA-ES on the flattened θ (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.covariance import (
    AdaptiveLearner,
    gaussian,
    spectrum_metrics,
    weighted_covariance,
)

MAX_CONDITION = 1e14
"""Largest condition number of C used for sampling (pycma's ``tolconditioncov``): smaller
eigenvalues are raised to this bound, e.g. where the cost ignores some directions of θ."""
STATE = ("sigma", "C", "B", "D", "p_sigma", "p_c")


POPULATIONS = ("rollouts", "hansen")


def hansen_population(n: int) -> int:
    """The default population λ = 4 + ⌊3 ln n⌋ of Hansen's tutorial (and pycma)."""
    return 4 + int(3 * math.log(n))


class CMAES(AdaptiveLearner):
    """CMA-ES with cumulative step-size adaptation, rank-one and rank-μ covariance updates,
    and by default the active update (negative weights for the worst λ − μ samples), as in the
    tutorial's Table 1 and pycma's defaults; batched over runs.

    The search space is θ flattened to n = d·p (only the DOFs that are explored, with a std that
    is not zero); the μ = ⌊λ/2⌋ best by total cost J are recombined with
    w_i ∝ ln((λ + 1)/2) − ln i, and with ``active`` the others enter the rank-μ update with the
    tutorial's negative weights (scaled by n / ‖C^(-1/2) y_i‖² and bounded so C stays positive
    definite). The search distribution is N(θ, σ² C), σ₀ = the largest ``noise_std`` and C₀
    diagonal with the ratio of each DOF's std to σ₀ squared (I for one std); a per-step std
    ``[T, d]`` (a task exploring in a time window, the dog) gives each DOF its largest std and
    leaves DOFs that are never explored out of the search. Each sample is held for the whole
    roll-out. The eigendecomposition C = B D² Bᵀ used for sampling is refreshed lazily, every
    1 / (10 n (c₁ + c_μ)) updates, as in the tutorial's code, and its condition number is kept
    at most :data:`MAX_CONDITION`. On-policy: no roll-out reuse.

    Args:
        dmp, theta, **kwargs: as :class:`~torchpi2.learners.covariance.AdaptiveLearner`
            (``"constant"`` exploration, no annealing).
        active: the active covariance update (Hansen's default); ``False``: positive weights
            only (the tutorial's basic algorithm).
        population: ``"rollouts"``: λ = the roll-outs per update K, so that every learner of a
            comparison runs the same K; ``"hansen"``: λ = 4 + ⌊3 ln n⌋, which replaces K.
    """

    name: ClassVar[str] = "cmaes"
    min_rollouts: ClassVar[int] = 4
    supports_reuse: ClassVar[bool] = False

    def __init__(
        self,
        dmp: DMP,
        theta: Tensor,
        *,
        active: bool = True,
        population: str = "rollouts",
        **kwargs: Any,
    ) -> None:
        if population not in POPULATIONS:
            raise ValueError(f"unknown cmaes population {population!r}; choose from {POPULATIONS}")
        super().__init__(dmp, theta, **kwargs)
        std = self.noise_std.max(0).values if self.noise_std.dim() == 2 else self.noise_std
        self.noise_std = std
        self.explored = (std > 0).repeat_interleave(dmp.n_basis).nonzero()[:, 0]  # [n]
        n = int(self.explored.numel())
        if population == "hansen":
            self.rollouts = max(self.min_rollouts, hansen_population(n))
        self.active, self.population = bool(active), population
        lam = self.rollouts
        self.mu = lam // 2
        prior = math.log((lam + 1) / 2) - torch.arange(1, lam + 1, dtype=dmp.dtype).log()
        positive, negative = prior[: self.mu], prior[self.mu :]
        mueff = float(positive.sum() ** 2 / positive.square().sum())
        self.c_sigma = (mueff + 2) / (n + mueff + 5)
        self.d_sigma = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + self.c_sigma
        self.c_c = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
        self.c_1 = 2 / ((n + 1.3) ** 2 + mueff)
        self.c_mu = min(1 - self.c_1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
        weights = torch.zeros(lam, dtype=dmp.dtype)
        weights[: self.mu] = positive / positive.sum()
        if self.active and bool((negative < 0).any()):
            mueff_neg = float(negative.sum() ** 2 / negative.square().sum())
            scale = min(
                1 + self.c_1 / self.c_mu,
                1 + 2 * mueff_neg / (mueff + 2),
                (1 - self.c_1 - self.c_mu) / (n * self.c_mu),
            )
            weights[self.mu :] = scale * negative / negative.abs().sum()
        self.weights = weights.to(dmp.device)  # [λ], best first
        self.chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n**2))  # E‖N(0, I)‖
        self.path_sigma_scale = math.sqrt(self.c_sigma * (2 - self.c_sigma) * mueff)
        self.path_c_scale = math.sqrt(self.c_c * (2 - self.c_c) * mueff)
        self.eigen_gap = 1 / (10 * n * (self.c_1 + self.c_mu))
        kw = {"dtype": dmp.dtype, "device": dmp.device}
        r = self.runs
        sigma = std.max()
        self.sigma = sigma.expand(r).clone()  # [R]
        self.D = (std / sigma).repeat_interleave(dmp.n_basis)[self.explored].expand(r, n).clone()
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
        """``[d]`` root mean variance σ² diag(C) of each DOF, averaged over runs (0 for a DOF
        that is not explored)."""
        var = self.sigma[:, None].square() * torch.diagonal(self.C, dim1=-2, dim2=-1)
        return self.embed(var).reshape(self.runs, self.dmp.dof, -1).mean(-1).sqrt().mean(0)

    def _draw(self, rollouts: int, generator: torch.Generator) -> HeldParams:
        """λ samples ε = σ B D z per run, the same at every time step."""
        eps = gaussian(self.B * self.D[:, None, :], rollouts, generator)  # [R, K, n]
        eps = self.embed(eps * self.sigma[:, None, None])
        return self.held_constant(eps.reshape(self.runs, rollouts, self.dmp.dof, -1))

    def embed(self, y: Tensor) -> Tensor:
        """``[..., n]`` of the searched coordinates → ``[..., d·p]`` (zero where unexplored)."""
        full = y.new_zeros((*y.shape[:-1], self.dmp.dof * self.dmp.n_basis))
        full[..., self.explored] = y
        return full

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        r, n = self.runs, self.C.shape[-1]
        order = immediate.sum(-1).argsort(dim=1)  # [R, λ], best first
        y = noise.first_step().reshape(r, -1, self.dmp.dof * self.dmp.n_basis)
        y = y[..., self.explored] / self.sigma[:, None, None]  # [R, λ, n]
        y = y.gather(1, order[..., None].expand(-1, -1, n))  # best first
        y_w = self.weights[: self.mu] @ y[:, : self.mu]  # [R, n]
        whitened = self.B @ ((self.B.mT @ y_w[..., None])[..., 0] / self.D)[..., None]
        p_sigma = (1 - self.c_sigma) * self.p_sigma + self.path_sigma_scale * whitened[..., 0]
        norm = p_sigma.norm(dim=-1)  # [R]
        decay = math.sqrt(1 - (1 - self.c_sigma) ** (2 * (self.updates + 1)))
        h_sigma = (norm / decay < (1.4 + 2 / (n + 1)) * self.chi_n).to(y.dtype)  # [R]
        p_c = (1 - self.c_c) * self.p_c + (h_sigma * self.path_c_scale)[:, None] * y_w
        lost = (1 - h_sigma) * self.c_c * (2 - self.c_c)  # [R]
        weights = self.weights.expand(r, -1)  # [R, λ]
        if self.active:
            # w°_i = w_i n / ‖C^(-1/2) y_i‖² for the negative weights (tutorial, eq. 46).
            mahalanobis = ((self.B.mT @ y.mT) / self.D[..., None]).square().sum(1)  # [R, λ]
            weights = torch.where(weights < 0, weights * n / mahalanobis, weights)
        keep = (1 + self.c_1 * lost - self.c_1 - self.c_mu * self.weights.sum())[:, None, None]
        C = weighted_covariance(y, weights).mul_(self.c_mu)  # rank μ (and active)
        C.baddbmm_(p_c[:, :, None], p_c[:, None, :], alpha=self.c_1)  # rank one
        C.addcmul_(keep, self.C)
        delta = self.embed(self.sigma[:, None] * y_w).reshape(self.theta.shape)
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
        return {
            **super().hparams(),
            "mu": self.mu,
            "active": int(self.active),
            "population": self.population,
        }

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
