"""PI²-CMA: PI² with covariance matrix adaptation (Stulp & Sigaud, ICML 2012)."""

from __future__ import annotations

from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.core import cost_to_go
from torchpi2.learners.covariance import CovarianceLearner
from torchpi2.learners.pi2 import PI2, H, path_integral_weights, steps_to_go, weight_entropy

VARIANTS = ("stulp2012", "pi2")


def remaining_steps(n: int, like: Tensor) -> Tensor:
    """``[n]`` the temporal weights N − i / Σ_i (N − i) of Stulp & Sigaud's eqs. 16 and 19."""
    remaining = steps_to_go(n, like)
    return remaining / remaining.sum()


class PI2CMA(CovarianceLearner, PI2):
    """PI²-CMA: exploration ε_k ~ N(0, Σ_d) held for the roll-out, PI²'s probabilities per time
    step, and the mean and the covariance both averaged over time.

    ``variant="stulp2012"`` (the default) is Stulp & Sigaud's Table 1: the cost-to-go
    S_k,i = Σ_{j≥i} r_k,j of the immediate costs (control cost of θ + ε, no projection M), P_k,i
    from PI²'s h = 10 exponentiation, θ_i = Σ_k P_k,i (θ + ε_k) and Σ_i = Σ_k P_k,i ε_k ε_kᵀ per
    step, then θ and Σ averaged over time with weights (N − i) alone (their eqs. 16, 19). As ε is
    held, both averages are those of one weight per roll-out, P̄_k = Σ_i (N − i) P_k,i / Σ_i
    (N − i): δθ = Σ_k P̄_k ε_k and Σ̂ = Σ_k P̄_k ε_k ε_kᵀ, positive semi-definite by construction.

    ``variant="pi2"`` keeps PI²'s mean update (Table 2 of Theodorou et al.: the projection M_t
    and eq. 38's (N − i) w_j,i time weights, the same code as :class:`~torchpi2.learners.PI2`)
    and averages the covariance the same way, entry (j, l) weighting step i by
    (N − i) √(w_j,i w_l,i): this is not in the paper, and an entry-wise average is not
    guaranteed positive semi-definite (the eigenvalue bound raises negative eigenvalues).
    With the covariance learning rate 0 it is PI² with ``"constant"`` exploration of std σ.

    Then Σ is blended and bounded as in
    :class:`~torchpi2.learners.covariance.CovarianceLearner`.

    Args:
        dmp, theta, **kwargs: as :class:`~torchpi2.learners.covariance.CovarianceLearner`.
        variant: ``"stulp2012"`` or ``"pi2"``.
    """

    name: ClassVar[str] = "pi2cma"

    def __init__(self, dmp: DMP, theta: Tensor, *, variant: str = "stulp2012", **kwargs: Any):
        if variant not in VARIANTS:
            raise ValueError(f"unknown pi2cma variant {variant!r}; choose from {VARIANTS}")
        super().__init__(dmp, theta, **kwargs)
        self.variant = variant

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        if self.variant == "stulp2012":
            P = path_integral_weights(cost_to_go(immediate), H)  # [R, K, T]
            mean_weights = P @ remaining_steps(P.shape[-1], P)  # [R, K]
            delta = (mean_weights[..., None, None] * noise.first_step()).sum(1)  # [R, d, p]
            metrics = {"learner/weight_entropy": weight_entropy(P)}
            metrics.update(self.adapt(noise, mean_weights))
            return delta, metrics
        c, P = self.probabilities(noise, costs)  # P [R, K, T]
        delta, metrics = self.mean_update(c, P)
        a = (steps_to_go(P.shape[-1], P)[:, None] * self.dmp.kernels).sqrt()  # [T, p]
        A = torch.einsum("tj,tl,rkt->rkjl", a, a, P) / (a.mT @ a)  # [R, K, p, p]
        metrics.update(self.adapt(noise, A))
        return delta, metrics

    def hparams(self) -> dict[str, float | int | str]:
        return {**super().hparams(), "variant": self.variant}
