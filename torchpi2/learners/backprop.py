"""A model-based reference: Adam on the exact gradient of the noiseless cost, by autograd.

Every cost of the reach, via-point and arm tasks is a differentiable function of θ: the DMP
roll-out is one linear map, the arm's forward kinematics is a pytorch-kinematics chain and the
costs are sums of squares. :class:`Backprop` differentiates the same total cost the learning
curves show,

    J(θ) = Σ_t q_t(θ) + T · ½ Σ_d r_d θ_dᵀθ_d ,

with ``torch.autograd`` through ``DMP.rollout``, the kinematics and the task cost, and takes one
Adam step per update. It does no exploration. A roll-out here is the one noiseless roll-out of θ
that is differentiated; like every learner's noiseless evaluation after the update, that one is
not counted, so ``total_rollouts`` grows by 1 per update.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.learners.core import Objective, UpdateError
from torchpi2.learners.learner import Learner, Step, TaskDefaults

LEARNING_RATE = 10.0
"""Adam's step α where none is tuned (the arm's tuned α is in ``torchpi2/settings.json``)."""
BETAS = (0.9, 0.999)
"""Adam's decay rates of the first and second moment estimates (Kingma & Ba's defaults)."""
EPS = 1e-8
"""Adam's ε, in the units of the gradient."""
LR_MIN = 0.01
"""Final fraction of α with ``lr_decay``."""


class Backprop(Learner):
    """Adam on ∇_θ J(θ), computed by autograd through roll-out, kinematics and cost.

    The R runs are independent: J is summed over runs before the backward pass, and Adam
    (one ``torch.optim.Adam`` over the ``[R, d, p]`` θ) works per element, so each run follows
    its own gradient. It does not explore, so it takes none of the sampling learners' settings
    (roll-outs, noise, exploration, annealing, reuse).

    Args:
        dmp: the DMP set.
        theta: initial parameters ``[d, p]`` or ``[R, d, p]``.
        learning_rate: Adam's step α, in θ units: the largest a parameter moves in one update is
            about α.
        lr_decay: if set, α falls linearly to :data:`LR_MIN` × α over this many updates and
            stays there (Adam with a constant α keeps jittering by about α around the optimum).
        control_weight: control-cost weight r_d, a float or ``[d]``.
    """

    name: ClassVar[str] = "backprop"

    def __init__(
        self,
        dmp: DMP,
        theta: Tensor,
        *,
        learning_rate: float = LEARNING_RATE,
        lr_decay: int | None = None,
        control_weight: float | Tensor = 0.0,
    ) -> None:
        if not (learning_rate > 0 and learning_rate < float("inf")):
            raise ValueError(f"learning rate must be a positive number, got {learning_rate}")
        if lr_decay is not None and lr_decay < 1:
            raise ValueError(f"lr_decay must be at least 1, got {lr_decay}")
        super().__init__(dmp, theta, control_weight=control_weight)
        self.learning_rate, self.lr_decay = float(learning_rate), lr_decay
        self._param = self.theta.clone()
        """The tensor ``_adam`` steps: θ is copied into it before a step and out of it after."""
        self._adam = torch.optim.Adam([self._param], lr=self.learning_rate, betas=BETAS, eps=EPS)

    @classmethod
    def defaults(cls, task: TaskDefaults) -> dict[str, Any]:
        """Only a learning rate, :data:`LEARNING_RATE`."""
        del task
        return {"learning_rate": LEARNING_RATE}

    @classmethod
    def unsuitable(cls, task: TaskDefaults) -> str | None:
        if not task.differentiable:
            return (
                f"needs a differentiable task; task {getattr(task, 'name', task)!r} is not (its "
                "cost is not a torch function of θ)"
            )
        return None

    def current_lr(self) -> float:
        """α of the next update (after the linear decay, if any)."""
        if self.lr_decay is None:
            return self.learning_rate
        return self.learning_rate * max(LR_MIN, 1.0 - self.updates / self.lr_decay)

    def gradient(self, objective: Objective) -> tuple[Tensor, Tensor]:
        """Noiseless cost J ``[R]`` of the current θ and its exact gradient ``[R, d, p]``."""

        def checked(params: Tensor) -> Tensor:
            q = objective(params)
            if not q.requires_grad:
                raise UpdateError(
                    "backprop: the objective's cost does not depend differentiably on theta "
                    "(is the task differentiable?); theta left unchanged"
                )
            return q

        theta = self.theta.detach().clone().requires_grad_(True)
        with torch.enable_grad():
            J = self.noiseless_cost(checked, theta)
            (grad,) = torch.autograd.grad(J.sum(), theta)
        return J.detach(), grad

    def _step(self, objective: Objective, generator: torch.Generator) -> Step:
        """J and ∇J by autograd → one Adam step (checked by :meth:`Learner.update`).

        ``generator`` is not used (no exploration); it is accepted for the common interface.

        Raises:
            UpdateError: J or its gradient is not finite, or the objective is not
                differentiable; θ and the optimiser state are unchanged.
        """
        del generator
        if not getattr(objective, "differentiable", True):
            name = getattr(objective, "name", type(objective).__name__)
            raise UpdateError(f"backprop needs a differentiable task; {name!r} is not")
        start = time.perf_counter()
        J, grad = self.gradient(objective)
        seconds = time.perf_counter() - start
        bad = ~(torch.isfinite(J) & torch.isfinite(grad).flatten(1).all(1))
        if bool(bad.any()):
            run = int(bad.nonzero()[0])
            raise UpdateError(
                f"cost {float(J[run])} or its gradient of run {run} is not finite; "
                "theta left unchanged"
            )
        lr = self.current_lr()
        with torch.no_grad():
            self._param.copy_(self.theta)
        self._param.grad = grad
        self._adam.param_groups[0]["lr"] = lr
        self._adam.step()
        self._param.grad = None
        delta = self._param.detach() - self.theta
        self.theta = self._param.detach().clone()
        self.updates += 1
        self.total_rollouts += 1
        metrics = {
            "charts/rollout_cost_mean": float(J.mean()),
            "learner/gradient_norm": float(grad.flatten(1).norm(dim=1).mean()),
            "learner/update_norm": float(delta.flatten(1).norm(dim=1).mean()),
            "learner/learning_rate": lr,
        }
        return Step(metrics, self.runs, seconds)

    def evaluate(self, objective: Objective) -> Tensor:
        with torch.no_grad():
            return super().evaluate(objective)

    def hparams(self) -> dict[str, float | int | str]:
        return {
            "learner": self.name,
            "learning_rate": self.learning_rate,
            "lr_decay": self.lr_decay or 0,
            "optimizer": "adam",
            "runs": self.runs,
        }

    def _moments(self) -> Tensor:
        """``[2, R, d, p]`` Adam's first and second moment estimates m, v (zeros before a step)."""
        state = self._adam.state[self._param]
        if not state:
            return torch.zeros(
                2, *self.theta.shape, dtype=self.theta.dtype, device=self.theta.device
            )
        return torch.stack([state["exp_avg"], state["exp_avg_sq"]])

    def _extra_state(self) -> dict[str, Any]:
        return {"adam_moments": self._moments()}

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        moments = torch.as_tensor(state["adam_moments"], dtype=self.theta.dtype)
        if moments.shape != (2, *self.theta.shape):
            raise ValueError(
                f"checkpoint Adam moments are {list(moments.shape)}, "
                f"learner has {[2, *self.theta.shape]}"
            )
        m, v = moments.to(self.theta.device).clone()
        # Adam's step count is the number of updates (one step each, and a failed one is undone)
        step = torch.tensor(float(self.updates), dtype=torch.float32)
        self._adam.state[self._param] = {"step": step, "exp_avg": m, "exp_avg_sq": v}

    def _snapshot(self) -> dict[str, Any]:
        """The attributes by reference, plus a copy of Adam's state, which its step changes in
        place."""
        adam = {k: v.clone() for k, v in self._adam.state[self._param].items()}
        return {**super()._snapshot(), "_adam_state": adam}

    def _restore(self, snapshot: dict[str, Any]) -> None:
        snapshot = dict(snapshot)
        adam = snapshot.pop("_adam_state")
        super()._restore(snapshot)
        self._adam.state[self._param] = adam
