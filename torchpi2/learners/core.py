"""The records and pure helpers of the learners.

What a learner asks for (:class:`Candidates`), what a learning run produced (:class:`History`),
the errors of a failed update, the objective's and the metrics sink's types, and the cost helpers
the learners share.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import torch
from torch import Tensor

from torchpi2.held import HeldParams

Objective = Callable[[Tensor], Tensor]
"""``params [R, K, T or 1, d, p] -> state costs q [R, K, T]`` (terminal cost on the last step).

An objective with a true attribute ``takes_held_params`` (every :class:`~torchpi2.tasks.Task`) is
given the asked parameters as :class:`~torchpi2.held.HeldParams` instead, which it can roll out
without expanding them over time."""


class MetricsSink(Protocol):
    """Where a learner records its metrics (see :mod:`torchpi2.logging`)."""

    def log_scalars(self, scalars: dict[str, float], step: int) -> None: ...


class UpdateError(ValueError):
    """An update could not be computed from these roll-outs; the learner's state is unchanged."""


class NonFiniteCostError(UpdateError):
    """A roll-out returned a NaN or infinite cost; the learner's state is unchanged."""


@dataclass(frozen=True)
class Candidates:
    """The candidates a learner asks to roll out: θ + ε per run and roll-out (what ``ask``
    returns and ``tell`` takes back with their costs).

    Attributes:
        held_params: parameters θ + ε_t to roll out, compact (dense ``[R, K, T, d, p]``).
        held_noise: their exploration noise ε_t, compact (dense ``[R, K, T, d, p]``).

    ``Candidates(params, noise)`` with ``[R, K, T, d, p]`` tensors also works (each time step
    its own segment).
    """

    held_params: HeldParams | Tensor
    held_noise: HeldParams | Tensor

    def __post_init__(self) -> None:
        for name in ("held_params", "held_noise"):
            value = getattr(self, name)
            if isinstance(value, Tensor):
                object.__setattr__(self, name, HeldParams.wrap(value))

    @property
    def params(self) -> Tensor:
        """``[R, K, T, d, p]`` θ + ε_t of every time step (expanded: for inspection)."""
        return self.held_params.dense()

    @property
    def noise(self) -> Tensor:
        """``[R, K, T, d, p]`` ε_t of every time step (expanded: for inspection)."""
        return self.held_noise.dense()

    def params_for(self, objective: Objective) -> HeldParams | Tensor:
        """The parameters in the form ``objective`` takes (see :data:`Objective`)."""
        if getattr(objective, "takes_held_params", False):
            return self.held_params
        return self.params


def control_cost(params: Tensor, weight: Tensor) -> Tensor:
    """Quadratic control cost ½ Σ_d r_d θ_dᵀθ_d.

    Args:
        params: ``[..., d, p]`` parameters.
        weight: ``[d]`` control-cost weight r_d per DOF.

    Returns:
        ``[...]`` cost.
    """
    return 0.5 * (params.square().sum(-1) * weight).sum(-1)


def projection_coefficients(noise: Tensor | HeldParams, basis: Tensor) -> Tensor:
    """c_t = g_tᵀ ε_t / g_tᵀ g_t, so that M_t ε_t = c_t g_t (M_t = g_t g_tᵀ / g_tᵀ g_t, R ∝ I).

    Args:
        noise: ``[..., T, d, p]``, or compact :class:`~torchpi2.held.HeldParams`.
        basis: ``[T, p]`` basis vectors g_t (their scale per DOF cancels in M_t).

    Returns:
        ``[..., T, d]``.
    """
    if isinstance(noise, HeldParams):
        return noise.dot(basis) / basis.square().sum(-1)[:, None]
    return (noise @ basis[:, :, None])[..., 0] / basis.square().sum(-1)[:, None]


def explored_mean(std: Tensor) -> Tensor:
    """Mean noise std for logging: over DOFs of a ``[d]`` std, over the explored (non-zero)
    entries of a ``[T, d]`` one."""
    return std[std > 0].mean() if std.dim() == 2 else std.mean()


def cost_to_go(costs: Tensor) -> Tensor:
    """S_i = Σ_{j≥i} c_j along the last dimension: ``[..., T] -> [..., T]``."""
    return costs.flip(-1).cumsum(-1).flip(-1)


@dataclass
class History:
    """What a learning run produced: one entry per update, the initial θ first.

    Attributes:
        noiseless: noiseless total cost J per run after each update, ``[R]`` tensors
            (:attr:`costs` stacks them).
        total_rollouts: roll-outs run per run after each update (0 first).
        wall_time_s: seconds spent in updates (ask, roll-outs, tell, noiseless evaluation).
        failure: why the loop stopped early (a failed update), else ``None``.
    """

    noiseless: list[Tensor] = field(default_factory=list)
    total_rollouts: list[int] = field(default_factory=list)
    wall_time_s: float = 0.0
    failure: str | None = None

    def record(self, cost: Tensor, total_rollouts: int) -> None:
        """Append one entry: the noiseless cost ``[R]`` and the roll-outs so far."""
        self.noiseless.append(cost.detach())
        self.total_rollouts.append(int(total_rollouts))

    @property
    def costs(self) -> Tensor:
        """``[U + 1, R]`` noiseless cost per entry and run."""
        return torch.stack(self.noiseless)

    def state_dict(self) -> dict[str, Any]:
        """Tensors, numbers and strings only (for checkpoints)."""
        return {
            "cost": self.costs.cpu() if self.noiseless else None,
            "total_rollouts": list(self.total_rollouts),
            "wall_time_s": self.wall_time_s,
            "failure": self.failure,
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any], device: torch.device | str = "cpu") -> History:
        """The history :meth:`state_dict` saved, its costs on ``device``."""
        cost = state["cost"]
        return cls(
            [] if cost is None else list(cost.to(device).unbind(0)),
            [int(n) for n in state["total_rollouts"]],
            float(state["wall_time_s"]),
            state["failure"],
        )


def check_tensor(value: Any, name: str, shape: tuple[int | None, ...]) -> Tensor:
    """``value`` if it is a tensor of ``shape`` (``None``: any size there), else ``ValueError``
    naming it as a checkpoint field."""
    if not isinstance(value, Tensor):
        raise ValueError(f"checkpoint {name} is not a tensor, got {type(value).__name__}")
    fits = value.dim() == len(shape) and all(
        n is None or n == m for n, m in zip(shape, value.shape, strict=True)
    )
    if not fits:
        want = ", ".join("*" if n is None else str(n) for n in shape)
        raise ValueError(f"checkpoint {name} is {list(value.shape)}, this run needs [{want}]")
    return value


def check_count(value: Any, name: str) -> int:
    """``value`` if it is an integer >= 0, else ``ValueError`` naming it as a checkpoint field."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"checkpoint {name} must be an integer >= 0, got {value!r}")
    return value


def _integer(name: str, value: Any) -> int:
    """``value`` as an ``int`` (numpy integers too); ``TypeError`` naming it for 15.5 or True."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    try:
        return operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {value!r}") from None
