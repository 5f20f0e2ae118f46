"""Exploration from an adapted covariance: the machinery PI²-CMA, PI^BB and CMA-ES share.

- :func:`weighted_covariance`: Σ̂ = Σ_k P_k ε_k ε_kᵀ of probability-weighted samples;
- :func:`bound_eigenvalues`: a covariance with its eigenvalues clamped to bounds, and a factor A
  with A Aᵀ = Σ to sample from;
- :func:`gaussian`: ε = A z, z ~ N(0, I), batched;
- :func:`spectrum_metrics`: the largest and smallest std and the condition number, for logging;
- :class:`AdaptiveLearner`: a :class:`~torchpi2.learners.sampling.SamplingLearner` that adapts
  its own exploration (PI²-CMA, PI^BB, CMA-ES, pycma): its options checked once, its one
  initial std, one draw held for the whole roll-out;
- :class:`CovarianceLearner`: an :class:`AdaptiveLearner` whose exploration is
  ε_d ~ N(0, Σ_d) per DOF, a full ``[p, p]`` covariance per DOF (block diagonal over DOFs), one
  draw held for the whole roll-out, re-estimated after every update from the learner's
  per-roll-out weights.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.learner import TaskDefaults
from torchpi2.learners.sampling import SamplingLearner

INITIAL_STD = 300.0
"""The adaptive learners' one setting: their initial exploration std in θ units, the same for
every task (``experiments/adaptive.py`` measures it on via-point, reach and the arm)."""
ADAPTIVE_KNOBS: dict[str, tuple[Any, ...]] = {
    "covariance_learning_rate": (1.0, 0.5, 0.2),
    "relative_floor": (0.01, 1e-4, 0.0),
    "min_std_fraction": (None, 1e-4),
}
"""The protocol's grid of the learners that adapt a covariance (PI²-CMA, PI^BB), the same on every
task: the covariance learning rate λ (1 is Stulp & Sigaud's and dmpbbo's), the floor on every
eigenvalue relative to the largest (0.01 is Stulp's ``lower_relative``) and an absolute floor on
the std as a fraction of σ₀ (none in the paper); σ₀ stays their one initial std."""


def weighted_covariance(samples: Tensor, weights: Tensor) -> Tensor:
    """Σ̂ = Σ_k P_k ε_k ε_kᵀ (about zero, the mean the samples were drawn around).

    Args:
        samples: ``[..., K, n]`` samples ε_k.
        weights: ``[..., K]`` their weights P_k (summing to one over ``K``).

    Returns:
        ``[..., n, n]``.
    """
    return (samples * weights[..., None]).mT @ samples


def bound_eigenvalues(
    covariance: Tensor,
    minimum: Tensor | float = 0.0,
    maximum: Tensor | float = math.inf,
    relative: float = 0.0,
) -> tuple[Tensor, Tensor, Tensor]:
    """Bound the eigenvalues of a symmetric ``[..., n, n]`` covariance, as Stulp's ``boundcovar``:
    first the absolute cap, then the floor max(``minimum``, ``relative`` × the largest eigenvalue).

    Args:
        covariance: ``[..., n, n]``.
        minimum, maximum: absolute bounds on the eigenvalues (variances), broadcastable to
            ``[..., 1]`` (0 and inf: none).
        relative: no eigenvalue below this fraction of the largest one of its matrix (Stulp's
            ``lower_relative``), in [0, 1].

    Returns:
        The bounded covariance ``[..., n, n]``, a factor A ``[..., n, n]`` with A Aᵀ = Σ, and the
        bounded eigenvalues ``[..., n]``. Negative eigenvalues (of a blend that is not PSD) are
        raised to the floor, or to 0 without one.
    """
    values, vectors = torch.linalg.eigh(covariance)
    values = torch.minimum(values, torch.as_tensor(maximum, dtype=values.dtype))
    floor = torch.maximum(
        torch.as_tensor(minimum, dtype=values.dtype), relative * values[..., -1:]
    ).clamp_min(0.0)
    values = torch.maximum(values, floor)
    factor = vectors * values.sqrt()[..., None, :]
    return factor @ factor.mT, factor, values


def gaussian(factor: Tensor, draws: int, generator: torch.Generator) -> Tensor:
    """``draws`` samples ε = A z, z ~ N(0, I), from each factor A with A Aᵀ = Σ.

    Args:
        factor: ``[R, ..., n, n]``, one factor per run (and, e.g., per DOF).
        draws: samples per factor ``K``.
        generator: source of randomness (on the factor's device).

    Returns:
        ``[R, K, ..., n]``; z is drawn in that layout, so A = σ I gives exactly σ z.
    """
    runs, *rest, n, _ = factor.shape
    z = torch.randn(
        (runs, draws, *rest, n), generator=generator, dtype=factor.dtype, device=factor.device
    )
    return (z.movedim(1, -2) @ factor.mT).movedim(-2, 1)


def spectrum_metrics(variances: Tensor) -> dict[str, float]:
    """``learner/`` metrics of covariances from their eigenvalues ``[..., n]``, averaged over the
    leading dimensions: the largest and smallest std and the condition number (their ratio,
    squared)."""
    largest = variances.max(-1).values
    smallest = variances.min(-1).values.clamp_min(torch.finfo(variances.dtype).tiny)
    return {
        "learner/std_max": float(largest.sqrt().mean()),
        "learner/std_min": float(smallest.sqrt().mean()),
        "learner/condition": float((largest / smallest).mean()),
    }


class AdaptiveLearner(SamplingLearner):
    """A sampling learner that adapts its own exploration: ``"constant"`` exploration (every
    basis function, one draw per roll-out), no annealing, and its one initial std
    :data:`INITIAL_STD` on every task (that it needs no tuning is what it is for).

    Args:
        dmp, theta, **kwargs: as :class:`~torchpi2.learners.sampling.SamplingLearner`; the noise
            std defaults to :data:`INITIAL_STD`.
    """

    def __init__(self, dmp: DMP, theta: Tensor, **kwargs: Any) -> None:
        mode = kwargs.get("exploration", "constant")
        if mode != "constant":
            raise ValueError(
                f"{self.name} explores all basis functions with one draw per roll-out from its "
                f"adapted covariance (exploration 'constant'), not {mode!r}"
            )
        if kwargs.get("anneal_updates") is not None:
            raise ValueError(f"{self.name} adapts its own exploration; it cannot be annealed")
        super().__init__(dmp, theta, **{"noise_std": INITIAL_STD, **kwargs, "exploration": mode})

    @classmethod
    def defaults(cls, task: TaskDefaults) -> dict[str, Any]:
        """The sampling learners' defaults with :data:`INITIAL_STD` and constant exploration."""
        return {**super().defaults(task), "noise_std": INITIAL_STD, "exploration": "constant"}

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """Its one initial std."""
        del per_update
        return [{"noise_std": INITIAL_STD}]

    def held_constant(self, eps: Tensor) -> HeldParams:
        """ε ``[R, K, d, p]`` held for the whole roll-out, in the compact form."""
        return HeldParams(eps, None, self.sampler.segment, self.sampler.mask)


class CovarianceLearner(AdaptiveLearner):
    """A learner exploring with ε_d ~ N(0, Σ_d) per DOF, held for the whole roll-out.

    Σ_d starts at σ_d² I (``noise_std``, the one setting to choose). After each update, from the
    subclass's per-roll-out weights P_k: Σ_d ← (1 − λ) Σ_d + λ Σ_k P_k ε_k,d ε_k,dᵀ with the
    covariance learning rate λ (1, as in Stulp & Sigaud 2012 and dmpbbo, by default), then the
    eigenvalues of Σ_d are bounded as in Stulp's code: none below ``relative_floor`` × the
    largest of Σ_d (``lower_relative``, 0.01), optionally none below (``min_std_fraction`` σ_d)²
    (an absolute floor) or above (``max_std_fraction`` σ_d)² (a cap); with neither, exploration
    can grow as well as shrink. ``covariance_decay`` γ replaces the adaptation by dmpbbo's
    ``UpdaterCovarDecay``, Σ_d ← γ² Σ_d. ``covariance_learning_rate = 0`` freezes Σ.

    The bounds before this version, [(0.01 σ_d)², σ_d²] with λ = 0.5 and no relative floor, are
    ``min_std_fraction=0.01, max_std_fraction=1, covariance_learning_rate=0.5,
    relative_floor=0``: exploration could then only shrink.

    Args:
        dmp, theta, **kwargs: as :class:`AdaptiveLearner` (``"constant"`` exploration, no
            annealing: the covariance adaptation sets the noise). A per-step std ``[T, d]`` (a task
            exploring in a time window, the dog) starts each DOF at its largest std.
        covariance_learning_rate: λ in [0, 1].
        relative_floor: lower bound on every eigenvalue of Σ_d relative to its largest, in
            [0, 1].
        min_std_fraction: absolute lower bound on the std along any direction, as a fraction of
            the initial std, in (0, 1]; ``None``: none.
        max_std_fraction: upper bound on it, at least 1; ``None``: none.
        covariance_decay: γ in (0, 1): Σ ← γ² Σ after every update instead of adapting it;
            ``None``: adapt.
    """

    min_rollouts: ClassVar[int] = 3

    def __init__(
        self,
        dmp: DMP,
        theta: Tensor,
        *,
        covariance_learning_rate: float = 1.0,
        relative_floor: float = 0.01,
        min_std_fraction: float | None = None,
        max_std_fraction: float | None = None,
        covariance_decay: float | None = None,
        **kwargs: Any,
    ) -> None:
        rate = float(covariance_learning_rate)
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f"covariance learning rate must be in [0, 1], got {rate}")
        if not 0.0 <= relative_floor <= 1.0:
            raise ValueError(f"relative floor must be in [0, 1], got {relative_floor}")
        if min_std_fraction is not None and not 0.0 < min_std_fraction <= 1.0:
            raise ValueError(f"min std fraction must be in (0, 1], got {min_std_fraction}")
        if max_std_fraction is not None and not max_std_fraction >= 1.0:
            raise ValueError(f"max std fraction must be at least 1, got {max_std_fraction}")
        if covariance_decay is not None and not 0.0 < covariance_decay < 1.0:
            raise ValueError(f"covariance decay must be in (0, 1), got {covariance_decay}")
        super().__init__(dmp, theta, **kwargs)
        if self.noise_std.dim() == 2:
            # A per-step std [T, d] (a task that explores only where it matters): one draw per
            # roll-out cannot follow a time window, so each DOF starts at its largest std; a
            # DOF never explored keeps a zero covariance.
            self.noise_std = self.noise_std.max(0).values
        self.explored = self.noise_std > 0  # [d]
        self.covariance_learning_rate = rate
        self.relative_floor = float(relative_floor)
        self.min_std_fraction, self.max_std_fraction = min_std_fraction, max_std_fraction
        self.covariance_decay = covariance_decay
        low = 0.0 if min_std_fraction is None else min_std_fraction
        self.min_variance = (low * self.noise_std).square()[:, None]  # [d, 1]
        if max_std_fraction is None:  # no cap (inf, also for a DOF that is not explored)
            self.max_variance = torch.full_like(self.min_variance, math.inf)
        else:
            self.max_variance = (max_std_fraction * self.noise_std).square()[:, None]
        eye = torch.eye(dmp.n_basis, dtype=dmp.dtype, device=dmp.device)
        variance = self.noise_std.square()[:, None, None] * eye  # [d, p, p]
        self.covariance = variance.expand(self.runs, -1, -1, -1).clone()  # [R, d, p, p]
        self.factor = self.covariance.sqrt()  # diagonal: A = σ I
        self.variances = variance.diagonal(dim1=-2, dim2=-1).expand(self.runs, -1, -1).clone()

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        del dmp
        return self.min_rollouts, (
            " (with 2 the h = 10 weighting gives the better one weight 0.99995, so the "
            "covariance estimate would be that one roll-out's outer product)"
        )

    def current_std(self) -> Tensor:
        """``[d]`` root mean variance of each DOF's covariance, averaged over runs."""
        return torch.diagonal(self.covariance, dim1=-2, dim2=-1).mean(-1).sqrt().mean(0)

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """Its one initial std at every point of :data:`ADAPTIVE_KNOBS`."""
        del per_update
        return [
            {"noise_std": INITIAL_STD, "options": tuple(zip(ADAPTIVE_KNOBS, values, strict=True))}
            for values in itertools.product(*ADAPTIVE_KNOBS.values())
        ]

    def _draw(self, rollouts: int, generator: torch.Generator) -> HeldParams:
        """ε ~ N(0, Σ_d) per run, roll-out and DOF, the same at every time step."""
        return self.held_constant(gaussian(self.factor, rollouts, generator))  # [R, K, d, p]

    def adapt(self, noise: HeldParams, weights: Tensor) -> dict[str, float]:
        """Re-estimate Σ from the roll-outs of this update.

        Args:
            noise: ε relative to the θ they were drawn around (held, so the first time step is
                used), compact (dense ``[R, K, T, d, p]``).
            weights: ``[R, K]`` probability of each roll-out, or ``[R, K, p, p]`` one per roll-out
                and covariance entry (Σ̂_jl = Σ_k P_k,jl ε_k,j ε_k,l, for PI²-CMA's temporal
                average).

        Returns:
            ``learner/`` metrics of the new covariance.
        """
        if self.covariance_decay is not None:
            self.covariance = self.covariance * self.covariance_decay**2
            self.factor = self.factor * self.covariance_decay
            self.variances = self.variances * self.covariance_decay**2
        elif self.covariance_learning_rate > 0:
            eps = noise.first_step()  # [R, K, d, p]
            if weights.dim() == 2:
                estimate = weighted_covariance(eps.transpose(1, 2), weights[:, None])
            else:
                estimate = torch.einsum("rkjl,rkdj,rkdl->rdjl", weights, eps, eps)
            rate = self.covariance_learning_rate
            blended = (1 - rate) * self.covariance + rate * estimate
            self.covariance, self.factor, self.variances = bound_eigenvalues(
                blended, self.min_variance, self.max_variance, self.relative_floor
            )
        return spectrum_metrics(self.variances[:, self.explored])

    def hparams(self) -> dict[str, float | int | str]:
        return {
            **super().hparams(),
            "covariance_learning_rate": self.covariance_learning_rate,
            "relative_floor": self.relative_floor,
            "min_std_fraction": self.min_std_fraction or 0.0,
            "max_std_fraction": self.max_std_fraction or 0.0,
            "covariance_decay": self.covariance_decay or 0.0,
        }

    def _extra_state(self) -> dict[str, Any]:
        return {k: getattr(self, k).clone() for k in ("covariance", "factor", "variances")}

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        cov = torch.as_tensor(state["covariance"]).to(self.covariance)
        if cov.shape != self.covariance.shape:
            raise ValueError(
                f"checkpoint covariance is {list(cov.shape)}, learner has "
                f"{list(self.covariance.shape)}"
            )
        self.covariance = cov
        self.factor = torch.as_tensor(state["factor"]).to(cov)
        self.variances = torch.as_tensor(state["variances"]).to(cov)
