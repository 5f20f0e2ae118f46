"""Batched inverse kinematics (damped least squares / Levenberg–Marquardt) of a
:class:`~torchpi2.robots.kinematics.KinematicChain`.

Shapes use ``...`` for leading batch dimensions, ``dof`` for the chain's actuated joints and ``F``
for its requested frames.
"""

from __future__ import annotations

from typing import Literal, overload

import torch
from torch import Tensor

from torchpi2.robots.kinematics import KinematicChain

__all__ = ["inverse_kinematics", "position_error"]


def position_error(chain: KinematicChain, q: Tensor, targets: Tensor) -> Tensor:
    """Distance of each requested frame from its target.

    Args:
        chain: the kinematic chain.
        q: joint values ``[..., dof]``.
        targets: target positions ``[..., F, 3]`` (broadcast against ``q``'s batch shape).

    Returns:
        ``[..., F]``, the Euclidean norm of ``positions(q) - targets``.
    """
    return torch.linalg.vector_norm(chain.positions(q) - targets, dim=-1)


@overload
def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = ...,
    tol: float = ...,
    damping: float = ...,
    return_error: Literal[False] = ...,
    max_step: float | None = ...,
) -> Tensor: ...


@overload
def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = ...,
    tol: float = ...,
    damping: float = ...,
    *,
    return_error: Literal[True],
    max_step: float | None = ...,
) -> tuple[Tensor, Tensor]: ...


def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = 100,
    tol: float = 1e-6,
    damping: float = 1e-3,
    return_error: bool = False,
    max_step: float | None = 0.5,
) -> Tensor | tuple[Tensor, Tensor]:
    """Joint values that put the requested frames at target positions (batched LM / DLS).

    Each iteration takes the damped-least-squares step ``Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e`` (or the
    equivalent ``(Jᵀ J + λ I)⁻¹ Jᵀ e`` when ``3F > dof``) for the stacked residual ``e`` of all
    frames, clamps ``q + Δq`` into the joint limits and keeps it only if it lowers the squared
    residual (Levenberg–Marquardt): then ``λ`` halves (down to ``1e-6·damping``), otherwise it
    grows tenfold. Every batch element has its own ``λ`` and stops once all its frames are
    within ``tol``. Runs without autograd; the result carries no gradient.

    It is a local method: it finds the solution near ``q0``. A joint that lands exactly on a limit
    where the chain is singular (a straight knee whose limit is 0) is a stationary point it cannot
    leave, so start from a configuration away from such poses (e.g. bent knees); check the
    returned error.

    Args:
        chain: the kinematic chain (e.g. a 12-DOF quadruped with its four feet as frames).
        targets: target positions ``[..., F, 3]`` in the root frame.
        q0: initial joint values ``[..., dof]``; clamped into the limits first. The batch shapes
            of ``targets`` and ``q0`` are broadcast.
        iterations: maximum number of iterations.
        tol: convergence threshold on each frame's distance to its target (metres).
        damping: initial damping ``λ`` (added to the diagonal, units of length²).
        return_error: also return the remaining per-frame distance.
        max_step: largest Euclidean norm of one step ``Δq`` (radians/metres); longer steps are
            shortened. Without it, steps near a singular configuration (e.g. a stretched arm) are
            huge and often end in a joint limit. ``None`` disables it.

    Returns:
        ``q [..., dof]`` or, with ``return_error``, ``(q, error [..., F])``.

    Raises:
        ValueError: on shapes that do not match the chain.
    """
    F, dof = chain.n_frames, chain.dof
    if targets.ndim < 2 or tuple(targets.shape[-2:]) != (F, 3):
        raise ValueError(f"targets must have shape [..., {F}, 3], got {list(targets.shape)}")
    chain._check_q(q0)
    if targets.dtype != chain.dtype:
        raise TypeError(f"targets have dtype {targets.dtype}, the chain {chain.dtype}")
    if iterations < 0 or not tol >= 0 or not damping > 0:
        raise ValueError("need iterations >= 0, tol >= 0 and damping > 0")
    batch = torch.broadcast_shapes(targets.shape[:-2], q0.shape[:-1])
    m = 3 * F
    target = targets.detach().expand(*batch, F, 3).reshape(-1, m)
    q = chain.clamp(q0.detach().expand(*batch, dof)).reshape(-1, dof).clone()
    n = q.shape[0]
    eye = torch.eye(min(m, dof), dtype=q.dtype, device=q.device)
    lam_min = 1e-6 * damping

    def evaluate(q_: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        p_, jac_ = chain.jacobian(q_)
        e_ = target - p_.reshape(n, m)
        return e_, jac_.reshape(n, m, dof), e_.view(n, F, 3).norm(dim=-1)

    with torch.no_grad():
        e, jac, err = evaluate(q)
        lam = torch.full((n,), float(damping), dtype=q.dtype, device=q.device)
        for _ in range(iterations):
            active = (err > tol).any(dim=-1)
            if not bool(active.any()):
                break
            reg = lam.view(n, 1, 1) * eye
            step = _dls_step(jac, e, reg, m <= dof)
            # Active set: a joint at a limit that the step pushes outwards is frozen and the step
            # re-solved without it, so that the other joints take over.
            blocked = ((q >= chain.upper) & (step > 0)) | ((q <= chain.lower) & (step < 0))
            if bool(blocked.any()):
                free = (~blocked).to(q.dtype).unsqueeze(-2)  # [n, 1, dof]
                step = _dls_step(jac * free, e, reg, m <= dof) * free.squeeze(-2)
            if max_step is not None:  # trust region: no leap across the workspace
                norm = torch.linalg.vector_norm(step, dim=-1, keepdim=True)
                step = step * (max_step / norm.clamp_min(max_step))
            q_new = torch.clamp(q + step, chain.lower, chain.upper)
            e_new, jac_new, err_new = evaluate(q_new)
            accept = active & (e_new.square().sum(-1) < e.square().sum(-1))
            q = torch.where(accept.unsqueeze(-1), q_new, q)
            e = torch.where(accept.unsqueeze(-1), e_new, e)
            jac = torch.where(accept.view(n, 1, 1), jac_new, jac)
            err = torch.where(accept.unsqueeze(-1), err_new, err)
            lam_next = torch.where(
                accept, (lam * 0.5).clamp_min(lam_min), (lam * 10.0).clamp_max(1e12)
            )
            lam = torch.where(active, lam_next, lam)
    q_out = q.reshape(*batch, dof)
    if return_error:
        return q_out, err.reshape(*batch, F)
    return q_out


def _dls_step(jac: Tensor, e: Tensor, reg: Tensor, wide: bool) -> Tensor:
    """Damped least-squares step ``[n, dof]`` for ``jac [n, m, dof]``, ``e [n, m]``.

    ``reg`` is ``λ I`` of size ``min(m, dof)``; ``wide`` (``m <= dof``) picks the smaller system.
    """
    jt = jac.transpose(-1, -2)  # [n, dof, m]
    if wide:
        return (jt @ torch.linalg.solve(jac @ jt + reg, e.unsqueeze(-1))).squeeze(-1)
    return torch.linalg.solve(jt @ jac + reg, (jt @ e.unsqueeze(-1))).squeeze(-1)
