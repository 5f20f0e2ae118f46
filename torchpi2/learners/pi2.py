"""Policy Improvement with Path Integrals, PI² (Table 2 of Theodorou, Buchli & Schaal 2010)."""

from __future__ import annotations

from functools import cached_property
from typing import ClassVar

import torch
from torch import Tensor

from torchpi2.held import HeldParams
from torchpi2.learners.core import cost_to_go
from torchpi2.learners.sampling import SamplingLearner

H = 10.0
"""Sensitivity of the exponentiated cost, the paper's h (used in all its evaluations)."""


def path_integral_weights(cost_to_go: Tensor, h: float = H) -> Tensor:
    """Probability of each roll-out per time step (eq. 35 with the min/max normalisation).

    P_k,i = exp(-h (S_k,i - min_k S_i) / (max_k S_i - min_k S_i)), normalised over the roll-outs;
    uniform where all roll-outs have the same cost-to-go.

    Args:
        cost_to_go: ``[..., K, T]`` S(τ_i,k).
        h: sensitivity.

    Returns:
        ``[..., K, T]`` weights that sum to one over ``K``.
    """
    low, high = torch.aminmax(cost_to_go, dim=-2, keepdim=True)
    span = high - low
    scaled = (cost_to_go - low) / span.masked_fill(span == 0, 1.0)
    return torch.softmax(-h * scaled, dim=-2)


def steps_to_go(n: int, like: Tensor) -> Tensor:
    """``[n]`` N − i for the time steps i = 0 … N − 1, of ``like``'s dtype and device: the
    weight of each step in the time averages of PI² (eq. 38) and PI²-CMA."""
    return torch.arange(n, 0, -1, dtype=like.dtype, device=like.device)


def time_weights(kernels: Tensor) -> Tensor:
    """``[T, p]`` (N - i) w_j,i / Σ_i (N - i) w_j,i, the weights of eq. 38 over time steps."""
    weight = steps_to_go(kernels.shape[0], kernels)[:, None] * kernels  # [T, p]
    return weight / weight.sum(0)


def per_run(x: Tensor, matrix: Tensor) -> Tensor:
    """``[R, a, c]`` x_r @ matrix for ``x`` ``[R, a, b]`` and ``matrix`` ``[b, c]``, one product
    per run (a batched product, not one ``[R·a, b]`` matrix product: each run's result is then
    bit for bit the same whatever the other runs hold)."""
    return torch.bmm(x, matrix.expand(x.shape[0], *matrix.shape))


def weight_entropy(P: Tensor) -> float:
    """Entropy of roll-out weights ``[R, K, ...]`` over ``K``, averaged over the rest."""
    return float(torch.special.entr(P).sum(1).mean())


class PI2(SamplingLearner):
    """PI² exactly as in Table 2, with optional roll-out reuse (Section 5.4).

    Per update, for every time step i: the cost-to-go of each roll-out
    S_i = Σ_{j≥i} q_j + ½ Σ_{j≥i} (θ + M_j ε_j)ᵀ R (θ + M_j ε_j) (φ is in q on the last step),
    its probability P from :func:`path_integral_weights`, and δθ_i = Σ_k P_k M_i ε_i,k; then the
    time average of eq. 38 gives δθ and θ ← θ + δθ. No learning rate; ``h`` is fixed at 10.
    """

    name: ClassVar[str] = "pi2"

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        return self.mean_update(*self.probabilities(noise, costs))

    def probabilities(self, noise: HeldParams, costs: Tensor) -> tuple[Tensor, Tensor]:
        """Projection coefficients c ``[R, K, T, d]`` (M_t ε_t = c_t g_t) and the probability P
        ``[R, K, T]`` of each roll-out per time step, from noise (compact; dense
        ``[R, K, T, d, p]``) and state costs ``[R, K, T]``."""
        held = self._active_draws(noise)
        if held is None:
            c = noise.dot(self.dmp.basis) / self._basis_square[:, None]  # [R, K, T, d]
            S = cost_to_go(self.projected_costs(c, costs))  # [R, K, T]
            return c, path_integral_weights(S, H)
        # The sampler's active draws: ε_t = h_seg(t) m_t, so c_t = h_seg(t) (g_t·m_t) / |g_t|²;
        # computed as [R, K, d, T] (returned as a view [R, K, T, d]).
        c = held * self._active["projection"]  # [R, K, d, T]
        control = self._control
        if control is not None:
            # The projected costs without ½ r|θ|², the same for every roll-out: it cancels in
            # the weights' normalisation (S - min_k S) / (max_k S - min_k S).
            r_theta_g = per_run(self.theta, self._active["basis_t"]) * control["weight"]
            inner = torch.addcmul(r_theta_g[:, None], c, control["half_r_g_square"])  # [R,K,d,T]
            costs = costs + torch.linalg.vecdot(c, inner, dim=-2)  # [R, K, T]
        return c.mT, path_integral_weights(cost_to_go(costs), H)

    def immediate_costs(self, noise: HeldParams | Tensor, costs: Tensor) -> Tensor:
        """``[R, K, T]`` immediate cost r_t = q_t + ½ Σ_d r_d |θ_d + ε_t,d|² of each roll-out
        (:meth:`SamplingLearner.immediate_costs`; for the sampler's active draws without their
        ``[R, K, T, d, p]`` form: ½ r |θ + h m|² = ½ r |θ|² + h (r θᵀm + ½ r |m|² h))."""
        if self._control is None:
            return costs
        held = self._active_draws(noise) if isinstance(noise, HeldParams) else None
        if held is None:
            return super().immediate_costs(noise, costs)
        fixed, weight = self._active, self._control["weight"]
        r_theta_m = self.theta.index_select(-1, fixed["active"]) * weight  # [R, d, T]
        inner = torch.addcmul(r_theta_m[:, None], held, fixed["half_r_m_square"])  # [R, K, d, T]
        theta_term = self._theta_term()[:, None, None]
        return (costs + theta_term) + torch.linalg.vecdot(held, inner, dim=-2)

    def _active_draws(self, noise: HeldParams) -> Tensor | None:
        """``[R, K, d, T]`` h_seg(t) of noise drawn in this learner's active form (constant part
        :func:`~torchpi2.learners.noise.shared_zero`, one value along this sampler's
        m_t), else ``None``."""
        sampler = self.sampler
        if noise.held is None or noise.base is not sampler.zero or noise.held.shape[-1] != 1:
            return None
        if noise.mask is not sampler.mask and not torch.equal(noise.mask, sampler.mask):
            return None
        return noise.scalar_steps  # computed once for the immediate and the projected costs

    @cached_property
    def _active(self) -> dict[str, Tensor]:
        """Constants of the active draws' products (computed once): ``projection`` ``[T]``
        (g_t·m_t) / |g_t|², ``basis_t`` ``[p, T]`` g, ``active`` ``[T]`` the basis function of
        the one-hot m_t (θᵀm_t = θ_active) and ``half_r_m_square`` ``[d, T]`` ½ r_d |m_t|². The
        sampler's m_t is one-hot wherever its draws hold one value per DOF (active mode, or
        p = 1)."""
        basis, mask = self.dmp.basis, self.sampler.mask
        return {
            "projection": (basis * mask).sum(-1) / self._basis_square,
            "basis_t": basis.T.contiguous(),
            "active": mask.argmax(-1),
            "half_r_m_square": 0.5 * self.control_weight[:, None] * mask.square().sum(-1),
        }

    def _theta_term(self) -> Tensor:
        """``[R]`` ½ Σ_d r_d |θ_d|²."""
        assert self._control is not None
        return (self.theta.square().sum(-1) * self._control["half_weight"]).sum(-1)

    def mean_update(self, c: Tensor, P: Tensor) -> tuple[Tensor, dict[str, float]]:
        """δθ ``[R, d, p]`` (time-averaged Σ_k P_k M_t ε_t,k) and the weight entropy."""
        # δθ_t = Σ_k P_k M_t ε_t,k = g_t Σ_k P_k c_t,k; its time average (eq. 38) is
        # [δθ]_j = Σ_t a_t,j g_t,j Σ_k P_k c_t,k with a the normalised weights of time_weights.
        weighted = (P[:, :, None] * c.mT).sum(1)  # [R, d, T]
        delta = per_run(weighted, self._time_weighted_basis)  # [R, d, p]
        return delta, {"learner/weight_entropy": weight_entropy(P)}

    @cached_property
    def _time_weighted_basis(self) -> Tensor:
        """``[T, p]`` a_t,j g_t,j: :func:`time_weights` of the DMP's kernels times its basis
        (computed once)."""
        return time_weights(self.dmp.kernels) * self.dmp.basis

    @cached_property
    def _basis_square(self) -> Tensor:
        """``[T]`` |g_t|² (computed once)."""
        return self.dmp.basis.square().sum(-1)

    @cached_property
    def _control(self) -> dict[str, Tensor] | None:
        """``None`` without a control cost, else its constants (computed once, for both forms of
        the projected costs): ``weight`` ``[d, 1]`` r_d (a column, for the ``[..., d, T]``
        products), ``half_weight`` ``[d]`` ½ r_d and ``half_r_g_square`` ``[d, T]`` ½ r_d |g_t|²."""
        weight = self.control_weight
        if not bool(weight.any()):
            return None
        return {
            "weight": weight[:, None],
            "half_weight": 0.5 * weight,
            "half_r_g_square": 0.5 * weight[:, None] * self._basis_square,
        }

    def projected_costs(self, coefficients: Tensor, costs: Tensor) -> Tensor:
        """``[R, K, T]`` r_t = q_t + ½ Σ_d r_d |θ_d + M_t ε_t,d|², the cost-to-go terms of Table 2.

        Args:
            coefficients: ``[R, K, T, d]`` c_t in M_t ε_t = c_t g_t (see projection_coefficients).
            costs: ``[R, K, T]`` state costs q.

        ½ r |θ + c g|² = ½ r |θ|² + c (r θᵀg + ½ r |g|² c) needs only ``[R, K, T, d]`` tensors.
        """
        control = self._control
        if control is None:
            return costs
        r_theta_g = per_run(self.theta, self.dmp.basis.mT).mT * control["weight"].mT  # [R, T, d]
        half_g_square = control["half_r_g_square"].mT  # [T, d]
        inner = torch.addcmul(r_theta_g[:, None], coefficients, half_g_square)  # [R, K, T, d]
        quadratic = torch.linalg.vecdot(coefficients, inner)  # [R, K, T]
        return (costs + self._theta_term()[:, None, None]) + quadratic
