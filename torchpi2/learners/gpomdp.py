"""GPOMDP / the policy-gradient-theorem estimator with the optimal time-dependent baseline
(Section 4.2.2)."""

from __future__ import annotations

from typing import ClassVar

from torch import Tensor

from torchpi2.learners.gradient import GradientLearner, optimal_baseline


class GPOMDP(GradientLearner):
    """∇J_k = E[Σ_j (r_j - b_k,j) Σ_{i≤j} ∇_θk ln p(a_i)], b_k,j = E[C_k,j² r_j] / E[C_k,j²].

    C_j = Σ_{i≤j} ∇ ln p is the score accumulated up to step j: a cost at step j is credited only
    to the exploration that came before it. The baseline uses C_j (Peters & Schaal 2008), of
    which the paper's per-step form is the special case of independent noise per step.
    """

    name: ClassVar[str] = "gpomdp"

    def gradient(self, noise: Tensor, immediate: Tensor) -> Tensor:
        C = self.scores(noise).cumsum(2)  # [R, K, T, d, p]
        r = immediate[..., None, None]  # [R, K, T, 1, 1]
        b = optimal_baseline(C.square(), r)  # [R, 1, T, d, p]
        return ((r - b) * C).sum(2).mean(1)
