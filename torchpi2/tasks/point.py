"""The 1-DOF tasks of Sections 5.1 (reaching) and 5.2 (via-point).

f_t in the paper's costs is taken to be the acceleration ÿ_t of the movement. Eq. 30 writes f_t for
the spring-damper term, but the text says the cost penalises "the acceleration of the movement",
and the authors' reference code penalises ÿ; the spring-damper term alone is not what the
movement does.
"""

from __future__ import annotations

from typing import ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.options import POSITIVE, Option
from torchpi2.tasks.base import Task, theta_weight


class Reach(Task):
    """1-DOF reaching (Section 5.1): from y₀ = 0 to g = 1 in 0.5 s.

    r_t = 0.5 ÿ_t² + 5000 θ̃ᵀθ̃ with θ̃ = θ / THETA_SCALE, and
    φ = 10000 (ẏ_N² + 10 (g - y_N)²).
    """

    name: ClassVar[str] = "reach"
    default_noise_std: ClassVar[float] = 20.0
    default_updates: ClassVar[int] = 200
    terminal_weight: ClassVar[float] = 10000.0
    """The weight of φ."""

    def __init__(
        self,
        goal: float = 1.0,
        duration: float = 0.5,
        dt: float = 0.01,
        n_basis: int = 10,
        acceleration_weight: float = 0.5,
        theta_penalty: float = 5000.0,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
    ) -> None:
        self.dmp = DMP([0.0], [goal], duration, dt, n_basis, dtype=dtype, device=device)
        self.acceleration_weight = acceleration_weight
        self.control_weight = theta_weight(theta_penalty, 1, dtype, self.dmp.device)

    def cost(self, trajectory: Trajectory) -> Tensor:
        q = self.acceleration_weight * trajectory.acceleration.square().sum(-1)
        y, yd = trajectory.position[..., -1, :], trajectory.velocity[..., -1, :]
        phi = self.terminal_weight * (yd.square() + 10.0 * (self.dmp.goal - y).square()).sum(-1)
        return torch.cat([q[..., :-1], (q[..., -1] + phi)[..., None]], dim=-1)


class ViaPoint(Task):
    """1-DOF via-point (Section 5.2): pass through G = 0.25 at t = 300 ms on the way to g = 1.

    r_300ms = 1e8 (G - y_300ms)², φ = 0, and no other cost ("only this single reward was given").
    ``control_weight`` adds w θ̃ᵀθ̃ per step if wanted (0 by default, as in the paper). For PoWER
    the task defines the probability-like reward r̃ = exp(-r / λ) (:meth:`log_reward`).
    """

    name: ClassVar[str] = "viapoint"
    default_noise_std: ClassVar[float] = 20.0
    default_updates: ClassVar[int] = 100
    options: ClassVar[tuple[Option, ...]] = (
        Option("via", float, "via-point G, the position to pass through", metavar="X"),
        Option(
            "via_time", float, "when to pass through G, seconds", check=POSITIVE, metavar="SECONDS"
        ),
    )

    def __init__(
        self,
        via: float = 0.25,
        via_time: float = 0.3,
        via_weight: float = 1e8,
        goal: float = 1.0,
        duration: float = 0.5,
        dt: float = 0.01,
        n_basis: int = 10,
        control_weight: float = 0.0,
        reward_temperature: float = 100.0,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
    ) -> None:
        if not reward_temperature > 0:
            raise ValueError(f"reward_temperature must be positive, got {reward_temperature}")
        if isinstance(via, bool) or not isinstance(via, (int, float)):
            raise ValueError(f"via must be one number (the 1-DOF task's G), got {via!r}")
        self.dmp = DMP([0.0], [goal], duration, dt, n_basis, dtype=dtype, device=device)
        self.via, self.via_weight = via, via_weight
        self.reward_temperature = reward_temperature
        self.via_time = via_time
        self.via_index = self.time_index(via_time)
        self.control_weight = theta_weight(control_weight, 1, dtype, self.dmp.device)

    def cost(self, trajectory: Trajectory) -> Tensor:
        q = torch.zeros_like(trajectory.position[..., 0])
        miss = trajectory.position[..., self.via_index, 0] - self.via
        q[..., self.via_index] = self.via_weight * miss.square()
        return q

    def log_reward(self, costs: Tensor) -> Tensor:
        """log r̃ for PoWER: r̃_300ms = exp(-r_300ms / λ), r̃ = 0 at every other step (Section 5.2).

        r̃ has the same optimum as r; λ is ``reward_temperature``.
        """
        log_r = torch.full_like(costs, -torch.inf)
        log_r[..., self.via_index] = -costs[..., self.via_index] / self.reward_temperature
        return log_r

    def describe(self) -> dict[str, float | int | str]:
        return {**super().describe(), "via": self.via, "via_time": self.via_time}

    def markers(self) -> list[tuple[float, float]]:
        return [(self.via_time, self.via)]
