"""Dynamic Movement Primitives as batched tensors (eq. 30-31 of Theodorou, Buchli & Schaal 2010).

One DMP per degree of freedom (DOF), all sharing one canonical system:

    ẋ = -α_x s x                                   canonical phase, x(0) = 1
    ż =  s (α_z (β_z (g - y) - z) + g_tᵀ (θ + ε_t))   transformation system
    ẏ =  s z
    [g_t]_j = w_j x / Σ_k w_k · (g - y₀),   w_j = exp(-0.5 h_j (x - c_j)²)

``s = 0.5 / duration`` is the speed factor of the authors' reference code (the paper's 1/τ), so a
movement of any duration runs through the same phase range x ∈ [exp(-α_x/2), 1].

Integration is explicit Euler with step ``dt``. Given the forcing term the transformation system is
linear, so a whole batch of roll-outs is one matrix product with a precomputed impulse response: no
Python loop over time steps.

Time convention: a roll-out has ``T = round(duration / dt)`` steps. Step ``i`` applies the
parameters ``θ + ε_i`` during ``[i dt, (i+1) dt)``. Recorded at index ``i`` are the position and
velocity at the end of the step, time ``(i+1) dt`` (so index ``T-1`` is the final state), and the
acceleration ÿ applied during the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from torchpi2.held import HeldParams

ALPHA_Z = 25.0
"""Spring constant of the transformation system (reference code)."""
BETA_Z = ALPHA_Z / 4.0
"""Damping ratio term; β_z = α_z / 4 makes the spring-damper critically damped."""
ALPHA_X = 25.0 / 3.0
"""Decay of the canonical phase; over a movement x falls from 1 to exp(-α_x / 2) ≈ 0.016."""
N_BASIS = 10
"""Default number of Gaussian basis functions per DOF."""
DURATION = 0.5
"""Default movement duration in seconds."""
DT = 0.01
"""Default integration step in seconds."""
WIDTH_FACTOR = 0.55
"""Kernel width: h_j = 1 / (0.55 Δc_j)², the last width repeated (reference code)."""


@dataclass(frozen=True)
class Trajectory:
    """Trajectories of a batch of DMP roll-outs, each ``[..., T, d]``."""

    position: Tensor
    velocity: Tensor
    acceleration: Tensor


def minimum_jerk(y0: Tensor, goal: Tensor, times: Tensor, duration: float) -> Trajectory:
    """Fifth-order polynomial from rest at ``y0`` to rest at ``goal``.

    Args:
        y0, goal: ``[d]`` start and end positions.
        times: ``[T]`` sample times in seconds.
        duration: movement time in seconds.

    Returns:
        Position, velocity and acceleration ``[T, d]``.
    """
    s = (times / duration).clamp(0.0, 1.0)[:, None]
    amp = (goal - y0)[None, :]
    pos = y0 + amp * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = amp * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    acc = amp * (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return Trajectory(pos, vel, acc)


class DMP:
    """A set of ``d`` one-dimensional DMPs with ``p`` basis functions each and a shared phase.

    Args:
        y0: ``[d]`` start positions.
        goal: ``[d]`` goal positions.
        duration: movement time in seconds.
        dt: integration step in seconds.
        n_basis: basis functions per DOF (``p``).
        amplitude: ``[d]`` scale of each DOF's forcing term; defaults to ``goal - y0`` as in eq. 31.
            Pass ones for a DOF whose goal equals its start, where eq. 31 would switch it off.
        phase_gated: multiply the basis by the phase x (eq. 31), so the forcing term fades and
            the movement ends at the goal; ``False`` keeps it to the end, so a movement can end
            anywhere (a reach whose target is not the DMP's goal).
        dtype: floating-point type of every tensor the DMP makes.
        device: device of every tensor the DMP makes.
    """

    def __init__(
        self,
        y0: Tensor | list[float],
        goal: Tensor | list[float],
        duration: float = DURATION,
        dt: float = DT,
        n_basis: int = N_BASIS,
        amplitude: Tensor | list[float] | None = None,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
        phase_gated: bool = True,
    ) -> None:
        kw = {"dtype": dtype, "device": device}
        self.y0 = torch.as_tensor(y0, **kw).reshape(-1)
        self.goal = torch.as_tensor(goal, **kw).reshape(-1)
        if self.y0.shape != self.goal.shape:
            raise ValueError(f"y0 has {self.y0.numel()} DOFs but goal has {self.goal.numel()}")
        if duration <= 0 or dt <= 0 or dt > duration:
            raise ValueError(f"need 0 < dt <= duration, got dt={dt}, duration={duration}")
        if n_basis < 1:
            raise ValueError(f"n_basis must be at least 1, got {n_basis}")
        self.duration, self.dt, self.n_basis = float(duration), float(dt), int(n_basis)
        self.n_steps = round(duration / dt)
        self.speed = 0.5 / duration
        amp = self.goal - self.y0 if amplitude is None else torch.as_tensor(amplitude, **kw)
        self.amplitude = amp.reshape(-1).expand_as(self.y0).clone()
        self.dtype, self.device = dtype, torch.device(device)
        self.phase_gated = bool(phase_gated)

        steps = torch.arange(self.n_steps, **kw)
        self.phase = (1.0 - ALPHA_X * self.speed * dt) ** steps
        """``[T]`` canonical phase x at the start of each step."""
        self.centers = torch.exp(-ALPHA_X * torch.linspace(0.0, 0.5, n_basis, **kw))
        gaps = self.centers.diff() if n_basis > 1 else torch.ones(1, **kw)
        self.widths = 1.0 / (WIDTH_FACTOR * torch.cat([gaps, gaps[-1:]])) ** 2
        self.kernels = torch.exp(-0.5 * self.widths * (self.phase[:, None] - self.centers) ** 2)
        """``[T, p]`` kernel activations w_j(x_t), unnormalised (used by PI²'s time averaging)."""
        gate = self.phase[:, None] if phase_gated else torch.ones_like(self.phase)[:, None]
        self.basis = self.kernels * gate / self.kernels.sum(-1, keepdim=True)
        """``[T, p]`` normalised basis w_j x / Σ_k w_k (w_j / Σ_k w_k if not ``phase_gated``),
        without the per-DOF amplitude (g - y₀)."""
        self.times = (steps + 1) * dt
        """``[T]`` time in seconds of the recorded states."""
        self._build_response()
        self._along: tuple[Tensor, Tensor] | None = None
        """The last held parameters' mask and its :meth:`HeldParams.along` the basis."""

    @property
    def dof(self) -> int:
        return self.y0.numel()

    @property
    def noise_scale(self) -> float:
        """1 / (a² √dt): a forcing term of S ξ · this adds S √dt ξ to the velocity ẏ = a z in
        one Euler step (ż gains a f dt and ẏ = a z), the increment S dW of dẏ = ÿ dt + S dW."""
        return 1.0 / (self.speed**2 * math.sqrt(self.dt))

    def _build_response(self) -> None:
        """Precompute the free response and the impulse response of the Euler recursion.

        The state (y, z) obeys s_{i+1} = A s_i + b (α_z β_z g + f_i) with b = (0, s dt), so
        s_{i+1} = A^{i+1} s_0 + Σ_{k≤i} A^{i-k} b (α_z β_z g + f_k).
        """
        a, dt, T = self.speed, self.dt, self.n_steps
        A = torch.tensor(
            [[1.0, a * dt], [-ALPHA_Z * BETA_Z * a * dt, 1.0 - ALPHA_Z * a * dt]],
            dtype=self.dtype,
            device=self.device,
        )
        b = torch.tensor([0.0, a * dt], dtype=self.dtype, device=self.device)
        impulse = torch.empty(T, 2, dtype=self.dtype, device=self.device)  # A^m b, m = 0..T-1
        power = b
        for m in range(T):
            impulse[m] = power
            power = A @ power
        steps = torch.arange(T, device=self.device)
        lag = steps[:, None] - steps[None, :]  # i - k
        causal = lag >= 0
        resp = impulse[lag.clamp(min=0)] * causal[..., None]  # [T, T, 2]
        self._resp_y, self._resp_z = resp[..., 0], resp[..., 1]
        self._resp = torch.cat([self._resp_y, self._resp_z])  # [2T, T]
        # Free response to the constant goal drive, from rest at y0.
        s = torch.stack([self.y0, torch.zeros_like(self.y0)])  # [2, d]
        drive = b[:, None] * (ALPHA_Z * BETA_Z * self.goal)[None, :]
        free = torch.empty(T + 1, 2, self.dof, dtype=self.dtype, device=self.device)
        free[0] = s
        for i in range(T):
            free[i + 1] = A @ free[i] + drive
        self._free = free  # [T+1, 2, d]

    def forcing(self, params: Tensor | HeldParams) -> Tensor:
        """Forcing term g_tᵀ (θ + ε_t).

        Args:
            params: ``[..., T, d, p]`` time-varying parameters θ + ε_t, ``[..., 1, d, p]`` for
                parameters constant in time (``theta.unsqueeze(-3)``), or :class:`HeldParams`
                (computed from its compact form, without expanding it over time).

        Returns:
            ``[..., T, d]`` forcing term.
        """
        if isinstance(params, HeldParams):
            if params.base.shape[-2:] != (self.dof, self.n_basis):
                raise ValueError(
                    f"parameters must be [..., d={self.dof}, p={self.n_basis}], "
                    f"got {tuple(params.base.shape)}"
                )
            if params.segment.numel() != self.n_steps:
                raise ValueError(
                    f"parameters must have T={self.n_steps} time steps, "
                    f"got {params.segment.numel()}"
                )
            if self._along is None or self._along[0] is not params.mask:
                self._along = (params.mask, params.along(self.basis))  # one mask per sampler
            return params.dot(self.basis, self._along[1]) * self.amplitude
        if params.dim() < 3 or params.shape[-2:] != (self.dof, self.n_basis):
            raise ValueError(
                f"parameters must be [..., T, d={self.dof}, p={self.n_basis}], "
                f"got {tuple(params.shape)}"
            )
        if params.shape[-3] not in (1, self.n_steps):
            raise ValueError(
                f"parameters must have T={self.n_steps} or 1 time steps, got {params.shape[-3]}"
            )
        if params.shape[-3] == 1:
            f = (params[..., 0, :, :] @ self.basis.T).transpose(-1, -2)
        else:
            f = (params @ self.basis[:, :, None])[..., 0]
        return f * self.amplitude

    def rollout(self, params: Tensor | HeldParams, noise: Tensor | None = None) -> Trajectory:
        """Integrate a batch of DMPs.

        Args:
            params: ``[..., T, d, p]`` parameters θ + ε_t per time step (any leading batch
                dimensions), ``[..., 1, d, p]`` for parameters constant in time, or
                :class:`HeldParams`.
            noise: ``[..., T, d]`` standard normal draws ξ of the stochastic system
                dẏ = ÿ dt + S dW, already scaled by S (:meth:`noise_scale` gives the factor
                that makes them act on the velocity as S √dt ξ per step); ``None``: noiseless.

        Returns:
            :class:`Trajectory` with position, velocity and acceleration ``[..., T, d]``.
        """
        f = self.forcing(params)
        if noise is not None:
            f = f + noise * self.noise_scale
        # One GEMM for both states: [2T, T] @ [T, batch·d].
        T = self.n_steps
        yz = (self._resp @ f.movedim(-2, 0).reshape(T, -1)).reshape(2 * T, *f.shape[:-2], self.dof)
        y = self._free[1:, 0] + yz[:T].movedim(0, -2)
        z = self._free[1:, 1] + yz[T:].movedim(0, -2)
        z_prev = torch.cat([torch.zeros_like(z[..., :1, :]), z[..., :-1, :]], dim=-2)
        acc = self.speed * (z - z_prev) / self.dt
        return Trajectory(y, self.speed * z, acc)

    def rollout_loop(self, params: Tensor | HeldParams) -> Trajectory:
        """Reference roll-out: the plain Euler step loop of the reference code.

        Same input and output as :meth:`rollout`; slow, for tests and benchmarks.
        """
        self.forcing(params)  # validates the shape
        if isinstance(params, HeldParams):
            params = params.dense()
        params = params.expand(*params.shape[:-3], self.n_steps, self.dof, self.n_basis)
        shape = (*params.shape[:-3], self.dof)
        y = self.y0.expand(shape).clone()
        z = torch.zeros(shape, dtype=self.dtype, device=self.device)
        x = torch.ones((), dtype=self.dtype, device=self.device)
        a = self.speed
        out = []
        for i in range(self.n_steps):
            w = torch.exp(-0.5 * self.widths * (x - self.centers) ** 2)
            g = w * (x if self.phase_gated else 1.0) / w.sum()
            f = (params[..., i, :, :] * g).sum(-1) * self.amplitude
            zd = a * (ALPHA_Z * (BETA_Z * (self.goal - y) - z) + f)
            yd = a * z
            x = x - ALPHA_X * a * x * self.dt
            z = z + zd * self.dt
            y = y + yd * self.dt
            out.append((y, a * z, a * zd))
        pos, vel, acc = (torch.stack(v, dim=-2) for v in zip(*out, strict=True))
        return Trajectory(pos, vel, acc)

    def fit(self, target: Trajectory) -> Tensor:
        """Shape parameters θ whose roll-out imitates a demonstration.

        The roll-out is linear in θ, so this is one least-squares problem per DOF on the
        discrete trajectory itself: minimise Σ_t (y_t - y*_t)² + (w (ẏ_t - ẏ*_t))², with
        ``w`` a tenth of the duration (in seconds).

        Args:
            target: demonstration at the recorded times :attr:`times` (position and velocity
                ``[T, d]``; acceleration is not used).

        Returns:
            ``[d, p]`` parameters θ.
        """
        w = 0.1 * self.duration
        amp = torch.where(self.amplitude != 0, self.amplitude, torch.ones_like(self.amplitude))
        G = self.basis[None] * amp[:, None, None]  # [d, T, p]
        design = torch.cat([self._resp_y @ G, w * self.speed * (self._resp_z @ G)], dim=1)
        residual = torch.cat(
            [
                target.position - self._free[1:, 0],
                w * (target.velocity - self.speed * self._free[1:, 1]),
            ]
        ).T  # [d, 2T]
        # QR ("gels"): the default pivoting driver's last bits depend on memory alignment, which
        # would break bit-identical resumes.
        return torch.linalg.lstsq(design, residual[..., None], driver="gels").solution[..., 0]

    def fit_minimum_jerk(self) -> Tensor:
        """θ ``[d, p]`` imitating a minimum-jerk movement from ``y0`` to ``goal`` (Section 5.1)."""
        return self.fit(minimum_jerk(self.y0, self.goal, self.times, self.duration))

    def most_active(self) -> Tensor:
        """``[T]`` index of the most active basis function at each step."""
        return self.kernels.argmax(-1)


def phase_segments(most_active: Tensor) -> Tensor:
    """Number runs of equal consecutive values: ``[T]`` → ``[T]`` segment ids 0, 0, 1, 1, 1, 2.

    Exploration noise is drawn once per segment and held while the same basis function stays most
    active (Section 5, footnote 10).
    """
    change = torch.ones_like(most_active, dtype=torch.long)
    change[1:] = (most_active[1:] != most_active[:-1]).long()
    return change.cumsum(0) - 1


__all__ = [
    "ALPHA_X",
    "ALPHA_Z",
    "BETA_Z",
    "DMP",
    "Trajectory",
    "minimum_jerk",
    "phase_segments",
]
