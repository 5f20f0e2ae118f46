"""Episodic Natural Actor-Critic with a constant offset J₀ (Section 4.2.3)."""

from __future__ import annotations

from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.core import UpdateError
from torchpi2.learners.gradient import GradientLearner
from torchpi2.options import Option

FISHER = ("block", "full")


class ENAC(GradientLearner):
    """Regress each roll-out's cost on its summed score: J_k ≈ (Σ_i ∇ ln p_k)ᵀ g + J₀.

    The least-squares solution [g; J₀] = (ΦᵀΦ)⁻¹ Φᵀ J, Φ_k = [Σ_i ∇ ln p(a_i,k)ᵀ, 1], is the
    natural gradient g (the Fisher matrix is ΦᵀΦ / K). ``fisher="block"`` estimates it per DOF,
    p + 1 unknowns per block, so it needs p + 1 roll-outs per update; ``"full"`` estimates one
    d·p + 1 system. Fewer roll-outs, or a singular system, is an error: no pseudo-inverse.
    """

    name: ClassVar[str] = "enac"
    options: ClassVar[tuple[Option, ...]] = (
        Option(
            "fisher",
            str,
            "Fisher matrix per DOF (needs p + 1 roll-outs) or full (d·p + 1)",
            choices=FISHER,
        ),
    )
    """The constructor keywords that are ``train.py`` flags (see :mod:`torchpi2.options`)."""

    def __init__(self, dmp: DMP, theta: Tensor, *, fisher: str = "block", **kwargs: Any):
        if fisher not in FISHER:
            raise ValueError(f"unknown Fisher form {fisher!r}; choose from {', '.join(FISHER)}")
        self.fisher = fisher
        super().__init__(dmp, theta, **kwargs)

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        if self.fisher == "block":
            return dmp.n_basis + 1, f" (per-DOF Fisher matrix: p + 1 = {dmp.n_basis + 1} unknowns)"
        n = dmp.dof * dmp.n_basis + 1
        return n, f" (full Fisher matrix: d·p + 1 = {n} unknowns)"

    def gradient(self, noise: HeldParams, immediate: Tensor) -> Tensor:
        score = self.score(noise)  # [R, K, d, p]
        J = immediate.sum(-1)  # [R, K]
        R, K, d, p = score.shape
        if self.fisher == "block":
            phi = score.permute(0, 2, 1, 3)  # [R, d, K, p]
            target = J[:, None, :, None].expand(R, d, K, 1)
        else:
            phi = score.reshape(R, 1, K, d * p)
            target = J[:, None, :, None]
        phi = torch.cat([phi, torch.ones_like(phi[..., :1])], dim=-1)
        gram = phi.mT @ phi
        try:
            solution = torch.linalg.solve(gram, phi.mT @ target)[..., 0]  # [R, blocks, n + 1]
        except torch.linalg.LinAlgError as err:
            raise UpdateError(
                f"enac: the {self.fisher} Fisher matrix of these {K} roll-outs is singular "
                f"({err}); theta left unchanged"
            ) from err
        return solution[..., :-1].reshape(R, d, p)

    def hparams(self) -> dict[str, float | int | str]:
        return {**super().hparams(), "fisher": self.fisher}
