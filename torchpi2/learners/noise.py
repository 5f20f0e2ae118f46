"""Exploration noise on DMP shape parameters.

Two modes:

- ``"active"`` (the paper's, Section 5 footnote 10): at every time step only the most active
  basis function of each DOF is perturbed; the noise is drawn anew when that index changes and held
  while it stays the most active one.
- ``"constant"``: every basis function is perturbed, with one draw held for the whole roll-out.
"""

from __future__ import annotations

import torch
from torch import Tensor

from torchpi2.dmp import DMP, phase_segments
from torchpi2.held import HeldParams

MODES = ("active", "constant")


_ZEROS: dict[tuple[int, int, torch.dtype, torch.device], Tensor] = {}


def shared_zero(dof: int, n_basis: int, dtype: torch.dtype, device: torch.device) -> Tensor:
    """``[d, p]`` zeros, one tensor per shape, dtype and device, never modified: every sampler's
    ``"active"`` draws have it as their constant part, so a learner can tell them apart."""
    key = (dof, n_basis, dtype, torch.device(device))
    if key not in _ZEROS:
        _ZEROS[key] = torch.zeros(dof, n_basis, dtype=dtype, device=device)
    return _ZEROS[key]


class NoiseSampler:
    """Draws ε for one DMP set, in the compact form :class:`~torchpi2.held.HeldParams`.

    Args:
        dmp: the DMP set whose time steps and basis functions are explored.
        mode: ``"active"`` or ``"constant"`` (see module docstring).
    """

    def __init__(self, dmp: DMP, mode: str = "active") -> None:
        if mode not in MODES:
            raise ValueError(f"unknown exploration mode {mode!r}; choose from {', '.join(MODES)}")
        self.mode = mode
        self.n_steps, self.dof, self.n_basis = dmp.n_steps, dmp.dof, dmp.n_basis
        active = dmp.most_active()
        if mode == "active":
            self.segment = phase_segments(active)  # [T] draw index of each step
            self.mask = torch.nn.functional.one_hot(active, dmp.n_basis).to(dmp.dtype)  # [T, p]
        else:
            self.segment = torch.zeros(dmp.n_steps, dtype=torch.long, device=dmp.device)
            self.mask = torch.ones(dmp.n_steps, dmp.n_basis, dtype=dmp.dtype, device=dmp.device)
        self.n_draws = int(self.segment[-1]) + 1
        first = torch.ones(dmp.n_steps, dtype=torch.bool, device=dmp.device)
        first[1:] = self.segment[1:] != self.segment[:-1]
        self.draw_starts = first
        """``[T]`` True at the time step where each held draw starts (for likelihoods)."""
        self.steps = torch.arange(dmp.n_steps, device=dmp.device)
        """``[T]`` each time step its own segment (the form of noise with a per-step std)."""
        self.starts = first.nonzero()[:, 0]
        """``[S]`` the time step where each held draw starts (computed once: no device sync)."""
        columns = self.mask[first].argmax(-1)
        self.distinct = mode == "constant" or columns.unique().numel() == columns.numel()
        """Whether every held draw perturbs a basis function of its own."""
        self.dtype, self.device = dmp.dtype, dmp.device
        self.zero = shared_zero(dmp.dof, dmp.n_basis, dmp.dtype, dmp.device)
        """``[d, p]`` the constant part of the ``"active"`` draws (:func:`shared_zero`)."""

    def sample(self, batch: tuple[int, ...], std: Tensor, generator: torch.Generator) -> HeldParams:
        """Draw exploration noise.

        Args:
            batch: leading shape, e.g. ``(R, K)`` for R runs of K roll-outs.
            std: ``[d]`` (or broadcastable) standard deviation per DOF, in θ units, or ``[T, d]``
                per time step and DOF (a held draw is scaled by the std of each step).
            generator: source of randomness (on the DMP's device).

        Returns:
            Noise ε whose :meth:`~torchpi2.held.HeldParams.dense` form is ``[*batch, T, d, p]``,
            zero outside the explored basis functions: ``base`` ``[*batch, d, p]`` holds the
            ``"constant"`` draws, ``held`` ``[*batch, S, d, 1]`` the ``"active"`` ones; with a
            per-step std, ``held`` is ``[*batch, T, d, 1 or p]``, one entry per step.
        """
        width = self.n_basis if self.mode == "constant" else 1
        draws = torch.randn(
            (*batch, self.n_draws, self.dof, width),
            generator=generator,
            dtype=self.dtype,
            device=self.device,
        )
        if std.dim() == 2:  # [T, d]: the held draws scaled per step, one "segment" per step
            per_step = draws.index_select(-3, self.segment) * std[:, :, None]  # [*batch, T, d, w]
            return HeldParams(self.zero, per_step, self.steps, self.mask)
        draws = draws * std.reshape(-1, 1)
        if self.mode == "constant":
            return HeldParams(draws[..., 0, :, :], None, self.segment, self.mask)
        return HeldParams(self.zero, draws, self.segment, self.mask)
