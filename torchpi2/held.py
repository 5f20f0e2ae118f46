"""Parameters held piecewise constant in time, in compact form (the exploration noise's shape).

:class:`HeldParams` stores θ_t = base + held[segment[t]] ⊙ m_t without materialising every time
step; :class:`~torchpi2.dmp.DMP` rolls it out directly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import torch
from torch import Tensor


def _broadcast(a: torch.Size, b: torch.Size) -> torch.Size:
    """The broadcast of two shapes (``torch.broadcast_shapes`` costs more than the products)."""
    if not a or a == b:  # the common cases: a constant part shared by the batch, or one shape
        return torch.Size(b)
    n = max(len(a), len(b))
    a, b = (1,) * (n - len(a)) + tuple(a), (1,) * (n - len(b)) + tuple(b)
    if any(x != y and 1 not in (x, y) for x, y in zip(a, b, strict=True)):
        raise ValueError(f"shapes {list(a)} and {list(b)} do not broadcast")
    return torch.Size(y if x == 1 else x for x, y in zip(a, b, strict=True))


@dataclass(frozen=True)
class HeldParams:
    """Parameters held piecewise constant in time, in compact form.

    θ_t = base + held[segment[t]] ⊙ m_t at every time step t: a part constant in time plus one
    value per held segment applied along the mask row m_t (for ``"active"`` exploration the
    one-hot of the most active basis function, with one scalar per DOF and segment). Nothing
    ``[..., T, d, p]`` is stored; :meth:`dense` expands it where a caller needs every time step.
    Any ``[..., T, d, p]`` tensor ε is ``HeldParams.wrap(ε)`` (one segment per time step).

    Attributes:
        base: ``[..., d, p]`` constant part (broadcastable against ``held``'s batch shape).
        held: ``[..., S, d, w]`` value per held segment and DOF, ``w`` = 1 (a scalar along m_t)
            or ``p``; ``None`` for parameters constant in time.
        segment: ``[T]`` segment index of each time step.
        mask: ``[T, p]`` direction m_t of the held value at each time step.
    """

    base: Tensor
    held: Tensor | None
    segment: Tensor
    mask: Tensor

    @classmethod
    def wrap(cls, params: Tensor) -> HeldParams:
        """Any ``[..., T, d, p]`` parameters, one segment per time step."""
        T, p = params.shape[-3], params.shape[-1]
        kw = {"dtype": params.dtype, "device": params.device}
        segment = torch.arange(T, device=params.device)
        return cls(torch.zeros(params.shape[-2:], **kw), params, segment, torch.ones(T, p, **kw))

    @cached_property
    def batch_shape(self) -> torch.Size:
        """Leading shape, e.g. ``(R, K)`` (computed once: the fields never change)."""
        if self.held is None:
            return self.base.shape[:-2]
        return _broadcast(self.base.shape[:-2], self.held.shape[:-3])

    @cached_property
    def shape(self) -> torch.Size:
        """Shape of :meth:`dense`: ``[..., T, d, p]``."""
        return torch.Size((*self.batch_shape, self.segment.numel(), *self.base.shape[-2:]))

    @property
    def starts(self) -> Tensor:
        """``[S]`` first time step of each held segment."""
        first = torch.ones_like(self.segment, dtype=torch.bool)
        first[1:] = self.segment[1:] != self.segment[:-1]
        return first.nonzero()[:, 0]

    def dense(self) -> Tensor:
        """``[..., T, d, p]`` θ_t of every time step (a view for parameters constant in time)."""
        base = self.base[..., None, :, :]
        if self.held is None:
            return base.expand(self.shape)
        return base + self._held_steps() * self.mask[:, None, :]

    def first_step(self) -> Tensor:
        """``[..., d, p]`` θ of the first time step (all of it for parameters constant in time)."""
        base = self.base.expand(*self.batch_shape, *self.base.shape[-2:])
        if self.held is None:
            return base
        return base + self.held[..., self.segment[0], :, :] * self.mask[0]

    def shift(self, offset: Tensor) -> HeldParams:
        """θ_t + offset for an offset ``[..., d, p]`` constant in time."""
        return HeldParams(self.base + offset, self.held, self.segment, self.mask)

    def _held_steps(self) -> Tensor:
        """``[..., T, d, w]`` the held value of every time step."""
        assert self.held is not None
        return self.held.index_select(-3, self.segment)

    @cached_property
    def scalar_steps(self) -> Tensor:
        """``[..., d, T]`` the held scalar of every time step, for held values with ``w`` = 1
        (computed once)."""
        assert self.held is not None and self.held.shape[-1] == 1
        return self.held[..., 0].mT.index_select(-1, self.segment)

    def dot(self, vectors: Tensor, along: Tensor | None = None) -> Tensor:
        """``[..., T, d]`` v_tᵀ θ_t,d for vectors ``[T, p]`` (e.g. the basis g_t); ``along``:
        ``[T, 1]`` m_t · v_t where the caller has it (:meth:`along`), else computed here."""
        out = (self.base @ vectors.mT).mT  # [..., T, d]
        if self.held is None:
            return out.expand(*self.batch_shape, *out.shape[-2:])
        held = self._held_steps()  # [..., T, d, w]
        if held.shape[-1] == 1:  # Σ_j held m_t,j v_t,j = held (m_t · v_t)
            along = self.along(vectors) if along is None else along
            return torch.addcmul(out, held[..., 0], along)
        return out + torch.einsum("...tdp,tp->...td", held, vectors * self.mask)

    def along(self, vectors: Tensor) -> Tensor:
        """``[T, 1]`` m_t · v_t for vectors ``[T, p]``."""
        return (vectors * self.mask).sum(-1, keepdim=True)

    def square_norm(self) -> Tensor:
        """``[..., T, d]`` |θ_t,d|² (``[..., 1, d]`` when constant in time)."""
        sq = self.base.square().sum(-1)[..., None, :]
        if self.held is None:
            return sq
        held = self._held_steps()  # [..., T, d, w]
        if held.shape[-1] == 1:
            # |b + h m_t|² = |b|² + h (2 b·m_t + h |m_t|²)
            h = held[..., 0]
            twice_cross = 2 * (self.base @ self.mask.mT).mT  # [..., T, d] 2 b·m_t
            inner = torch.addcmul(twice_cross, h, self.mask.square().sum(-1, keepdim=True))
            return torch.addcmul(sq, h, inner)
        cross = (held * self.mask[:, None, :] * self.base[..., None, :, :]).sum(-1)
        square = (held * self.mask[:, None, :]).square().sum(-1)
        return sq + 2 * cross + square

    def total(self, starts: Tensor | None = None) -> Tensor:
        """``[..., d, p]`` base + Σ_s held_s ⊙ m_(start of s): every draw counted once."""
        if self.held is None:
            return self.base.expand(*self.batch_shape, *self.base.shape[-2:])
        at = self.mask[self.starts if starts is None else starts]  # [S, p]
        if self.held.shape[-1] == 1:
            return self.base + torch.einsum("...sd,sp->...dp", self.held[..., 0], at)
        return self.base + torch.einsum("...sdp,sp->...dp", self.held, at)

    def select(self, index: Tensor) -> HeldParams:
        """The entries ``index [R, k]`` along dimension 1 of a ``[R, K]`` batch."""
        batch = self.batch_shape

        def pick(t: Tensor, tail: int) -> Tensor:
            t = t.expand(*batch, *t.shape[t.dim() - tail :])
            where = index.reshape(*index.shape, *[1] * tail).expand(*index.shape, *t.shape[2:])
            return t.gather(1, where)

        held = None if self.held is None else pick(self.held, 3)
        return HeldParams(pick(self.base, 2), held, self.segment, self.mask)

    def cat(self, other: HeldParams) -> HeldParams:
        """This batch followed by ``other`` along dimension 1 (same segments and mask)."""
        if (self.held is None) != (other.held is None):
            raise ValueError("cannot join parameters with and without held segments")
        runs = _broadcast(self.batch_shape[:1], other.batch_shape[:1])

        def join(a: Tensor, b: Tensor, tail: int) -> Tensor:
            a = a.expand(*runs, self.batch_shape[1], *a.shape[a.dim() - tail :])
            b = b.expand(*runs, other.batch_shape[1], *b.shape[b.dim() - tail :])
            return torch.cat([a, b], dim=1)

        held = None
        if self.held is not None and other.held is not None:
            held = join(self.held, other.held, 3)
        return HeldParams(join(self.base, other.base, 2), held, self.segment, self.mask)


__all__ = ["HeldParams"]
