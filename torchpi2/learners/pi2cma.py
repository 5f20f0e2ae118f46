"""PI²-CMA: PI² with covariance matrix adaptation (Stulp & Sigaud, ICML 2012)."""

from __future__ import annotations

from typing import ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import HeldParams
from torchpi2.learners.covariance import CovarianceLearner
from torchpi2.learners.pi2 import PI2


class PI2CMA(CovarianceLearner, PI2):
    """PI²'s mean update (Table 2: per time step, then the time average of eq. 38) from
    exploration ε_d ~ N(0, Σ_d) held for the roll-out, and Σ re-estimated from the same
    probabilities, averaged over time as the mean is (eq. 38 weights step i of basis function j by
    (N − i) w_j,i; entry (j, l) here by (N − i) √(w_j,i w_l,i)):

        [Σ̂_d]_jl = Σ_i (N − i) √(w_j,i w_l,i) Σ_k P_k,i ε_k,dj ε_k,dl / Σ_i (N − i) √(w_j,i w_l,i),

    so each basis function's variance comes from the probabilities of the steps where it acts;
    then blended and bounded as in :class:`~torchpi2.learners.covariance.CovarianceLearner`.
    With the covariance learning rate 0 it is PI² with ``"constant"`` exploration of std σ.
    """

    name: ClassVar[str] = "pi2cma"

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        c, P = self.probabilities(noise, costs)  # P [R, K, T]
        delta, metrics = self.mean_update(c, P)
        n = P.shape[-1]
        remaining = torch.arange(n, 0, -1, dtype=P.dtype, device=P.device)  # N - i
        a = (remaining[:, None] * self.dmp.kernels).sqrt()  # [T, p]
        A = torch.einsum("tj,tl,rkt->rkjl", a, a, P) / (a.mT @ a)  # [R, K, p, p]
        metrics.update(self.adapt(noise, A))
        return delta, metrics
