"""Shared machinery of the policy-gradient learners (Section 4.2): a step along an estimate.

REINFORCE, GPOMDP and eNAC differ only in how they estimate the gradient of the expected cost
from one batch of roll-outs; the step θ ← θ - α ĝ, the learning rate and the metrics live here.
They are on-policy, so roll-out reuse is refused.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.core import UpdateError
from torchpi2.learners.learner import TaskDefaults
from torchpi2.learners.sampling import SamplingLearner

NOISES = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)
"""The protocol's noise std grid of the gradient learners: three decades, lower than PI²'s (they
were tuned at 1-10)."""
COARSE_RATES = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)
"""Their first learning-rate grid (10× steps), refined by :meth:`GradientLearner.refine_space`."""
REFINE_STEPS = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
"""Factors around the coarse winner's learning rate: 2× steps spanning 64×."""


def optimal_baseline(score_sq: Tensor, returns: Tensor) -> Tensor:
    """Variance-minimising baseline b = E[s² R] / E[s²] over roll-outs (dimension 1).

    Args:
        score_sq: ``[R, K, ...]`` squared (summed) log-likelihood gradients per component.
        returns: ``[R, K, ...]`` costs, broadcastable to ``score_sq``.

    Returns:
        ``[R, 1, ...]``; where no roll-out explored a component (E[s²] = 0), the mean return.
    """
    num = (score_sq * returns).mean(1, keepdim=True)
    den = score_sq.mean(1, keepdim=True)
    mean = returns.mean(1, keepdim=True).expand_as(num)
    return torch.where(den > 0, num / den.clamp_min(torch.finfo(den.dtype).tiny), mean)


class GradientLearner(SamplingLearner):
    """A learner that steps against a gradient estimate: θ ← θ - α ĝ (costs are minimised).

    Args:
        learning_rate: α, in θ² per unit of cost (tuned per task, as in the paper).
        **kwargs: see :class:`~torchpi2.learners.sampling.SamplingLearner`.
    """

    supports_reuse: ClassVar[bool] = False
    knobs: ClassVar[tuple[str, ...]] = ("learning_rate", "noise_std")

    @classmethod
    def defaults(cls, task: TaskDefaults) -> dict[str, Any]:
        """The sampling learners' defaults; no default learning rate (it is tuned per task)."""
        return {**super().defaults(task), "learning_rate": None}

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """The noise std on :data:`NOISES` × the learning rate on :data:`COARSE_RATES`, annealed
        or not."""
        del per_update
        return [
            {"noise_std": noise, "learning_rate": rate, "anneal": anneal}
            for noise in NOISES
            for rate in COARSE_RATES
            for anneal in (False, True)
        ]

    @classmethod
    def refine_space(cls, best: dict[str, Any]) -> list[dict[str, Any]]:
        """The learning rate in 2× steps around ``best``'s (×1/8 … ×8), at its noise and the
        neighbouring noises of :data:`NOISES`, annealed or not."""
        if best.get("learning_rate") is None:
            return []
        noise = best["noise_std"]
        i = NOISES.index(noise) if noise in NOISES else None
        noises = [noise] if i is None else list(NOISES[max(0, i - 1) : i + 2])
        return [
            {**best, "noise_std": n, "learning_rate": best["learning_rate"] * f, "anneal": anneal}
            for n in noises
            for f in REFINE_STEPS
            for anneal in (False, True)
        ]

    def __init__(self, dmp: DMP, theta: Tensor, *, learning_rate: float = 1e-3, **kwargs: Any):
        if not (learning_rate > 0 and learning_rate < float("inf")):
            raise ValueError(f"learning rate must be a positive number, got {learning_rate}")
        super().__init__(dmp, theta, **kwargs)
        self.learning_rate = float(learning_rate)

    def score(self, noise: HeldParams) -> Tensor:
        """Log-likelihood gradient ∇_θ ln p of each roll-out's exploration, ``[R, K, d, p]``.

        Each held draw ε ~ N(0, σ²) contributes ε / σ² once, at the time step where it is drawn;
        summed over time this is the score of the whole roll-out, computed from the draws
        without expanding them over time. Valid for freshly drawn noise only (not for
        re-expressed, reused roll-outs, which these learners refuse). With a per-step std
        ``[T, d]`` (its noise is drawn per step, see :class:`NoiseSampler`) it is the sum of
        :meth:`scores`.
        """
        if not self.is_drawn(noise) or self.current_std().dim() == 2:
            return self.scores(noise).sum(2)
        std = self.current_std()[:, None]  # [d, 1]
        return noise.total(self.sampler.starts) / std.square()

    def scores(self, noise: HeldParams | Tensor) -> Tensor:
        """Per-time-step log-likelihood gradients ``[R, K, T, d, p]``: ε / σ² where a held draw
        starts, 0 elsewhere (expanded over time; :meth:`score` is their sum). With a per-step
        std ``[T, d]``, σ is the std at that step, and a draw that starts where σ = 0
        contributes nothing. ``noise`` may also be a dense ``[R, K, T, d, p]`` tensor."""
        dense = noise if isinstance(noise, Tensor) else noise.dense()
        std = self.current_std()
        if std.dim() == 2:  # [T, d]: per time step
            inv = torch.where(std > 0, std.square().reciprocal(), torch.zeros_like(std))
            return dense * (self.sampler.draw_starts[:, None] * inv)[:, :, None]
        std = std[:, None]  # [d, 1]
        return dense * self.sampler.draw_starts[:, None, None] / std.square()

    def is_drawn(self, noise: HeldParams) -> bool:
        """Whether ``noise`` is in the compact form this learner's sampler draws."""
        segment, mask = self.sampler.segment, self.sampler.mask
        if noise.segment is segment and noise.mask is mask:
            return True
        return (
            noise.segment.shape == segment.shape
            and bool(torch.equal(noise.segment, segment))
            and bool(torch.equal(noise.mask, mask))
        )

    @abstractmethod
    def gradient(self, noise: HeldParams, immediate: Tensor) -> Tensor:
        """``[R, d, p]`` estimate of the gradient of the expected cost from one batch.

        Args:
            noise: exploration of the roll-outs, compact (dense ``[R, K, T, d, p]``).
            immediate: ``[R, K, T]`` their immediate costs r_t, control cost of θ + ε included
                (:meth:`~torchpi2.learners.sampling.SamplingLearner.immediate_costs`); J = Σ_t r_t.
        """

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        grad = self.gradient(noise, immediate)
        if not bool(torch.isfinite(grad).all()):
            raise UpdateError(f"{self.name} gradient estimate is not finite; theta left unchanged")
        norm = grad.flatten(1).norm(dim=1).mean()
        return -self.learning_rate * grad, {
            "learner/gradient_norm": float(norm),
            "learner/step_size": float(self.learning_rate * norm),
        }

    def hparams(self) -> dict[str, float | int | str]:
        return {**super().hparams(), "learning_rate": self.learning_rate}
