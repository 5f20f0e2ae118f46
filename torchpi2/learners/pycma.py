"""pycma, Hansen's reference CMA-ES, as a learner: one ``cma.CMAEvolutionStrategy`` per run."""

from __future__ import annotations

import io
import pickle
from typing import Any, ClassVar

import numpy as np
import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.covariance import AdaptiveLearner


class NormalSource:
    """pycma's ``randn`` option: ``randn(number, dimension)`` standard normal draws from the
    torch generator of the current :meth:`PyCMA.ask`, so that pycma's samples come from the
    job's one generator (pycma would otherwise seed and use NumPy's global one). Zeros before
    any generator is set (a ``tell`` without ``ask``); the generator is not pickled."""

    def __init__(self) -> None:
        self.generator: torch.Generator | None = None

    def __call__(self, *shape: int) -> np.ndarray:
        if self.generator is None:
            return np.zeros(shape)
        draws = torch.randn(
            shape, generator=self.generator, dtype=torch.float64, device=self.generator.device
        )
        return draws.cpu().numpy()

    def __getstate__(self) -> dict[str, Any]:
        return {"generator": None}


NUMPY_NAMES = {
    ("numpy", "dtype"),
    ("numpy", "ndarray"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy.linalg", "eigh"),
    (__name__, "NormalSource"),
}
"""What a pickled strategy may reference besides pycma's classes (:class:`StrategyUnpickler`)."""


class StrategyUnpickler(pickle.Unpickler):
    """Unpickles pycma strategies only: classes of ``cma``, the NumPy arrays and generators they
    hold and :class:`NormalSource`, nothing else (checkpoints are otherwise loaded with
    ``weights_only=True``; this keeps a checkpoint from naming arbitrary callables)."""

    def find_class(self, module: str, name: str) -> Any:
        if module.split(".")[0] == "cma" or (module, name) in NUMPY_NAMES:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"checkpoint's pycma state names {module}.{name}")


def import_cma() -> Any:
    """The ``cma`` module, or a clear error naming the package to install."""
    try:
        import cma
    except ImportError as err:
        raise ValueError(
            "learner 'pycma' needs the optional package cma (pip install cma, or the 'test' "
            "extra: pip install -e '.[test]')"
        ) from err
    return cma


class PyCMA(AdaptiveLearner):
    """CMA-ES by pycma itself, so that every task can be run against the reference
    implementation (compare :class:`~torchpi2.learners.CMAES`, torchpi2's batched version).

    Each run r has its own ``cma.CMAEvolutionStrategy(θ_r, σ₀)`` with the population λ = the
    roll-outs per update K, ``CMA_stds`` the ratio of each DOF's std to σ₀ (σ₀ the largest
    ``noise_std``), pycma's defaults otherwise (active CMA unless ``active=False``), no
    termination criterion (the learner runs its updates), and normal draws from the generator
    passed to :meth:`ask` (:class:`NormalSource`). ``ask`` returns the strategy's samples as held
    exploration ε = x − θ; ``tell`` passes the roll-outs θ + ε and their total costs J to each
    strategy (``check_points=False``: pycma takes them as they are) and sets θ_r to its new
    mean. The search space is θ flattened
    (the explored DOFs only, as :class:`~torchpi2.learners.CMAES`).

    The runs are a Python loop over R strategies of NumPy arrays (pycma is not batched); that is
    the price of running the reference code itself. Needs the optional package ``cma``. On-policy:
    no roll-out reuse.

    Args:
        dmp, theta, **kwargs: as :class:`~torchpi2.learners.covariance.AdaptiveLearner`
            (``"constant"`` exploration, no annealing).
        active: pycma's ``CMA_active`` (its default, True).
    """

    name: ClassVar[str] = "pycma"
    min_rollouts: ClassVar[int] = 4
    supports_reuse: ClassVar[bool] = False

    def __init__(self, dmp: DMP, theta: Tensor, *, active: bool = True, **kwargs: Any) -> None:
        self.cma = import_cma()
        super().__init__(dmp, theta, **kwargs)
        std = self.noise_std.max(0).values if self.noise_std.dim() == 2 else self.noise_std
        self.noise_std = std
        self.explored = (std > 0).repeat_interleave(dmp.n_basis).nonzero()[:, 0]  # [n]
        self.sigma0 = float(std.max())
        self.stds = (std / std.max()).repeat_interleave(dmp.n_basis)[self.explored]
        self.active = bool(active)
        self.strategies = self._start()

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        del dmp
        return self.min_rollouts, " (pycma recombines μ = ⌊K/2⌋ ≥ 2 parents)"

    def _start(self) -> list[Any]:
        """One strategy per run, from θ_r; each with its own :class:`NormalSource`."""
        flat = self.theta.reshape(self.runs, -1)[:, self.explored].cpu().numpy()
        strategies = []
        for r in range(self.runs):
            options = {
                "popsize": self.rollouts,
                "CMA_active": self.active,
                "CMA_stds": self.stds.cpu().numpy(),
                "randn": NormalSource(),
                "seed": float("nan"),
                "verbose": -9,
                "verb_log": 0,
                "tolfun": 0,
                "tolfunhist": 0,
                "tolx": 0,
                "tolstagnation": float("inf"),
                "tolflatfitness": float("inf"),
                "maxiter": float("inf"),
            }
            strategies.append(self.cma.CMAEvolutionStrategy(flat[r], self.sigma0, options))
        return strategies

    def current_std(self) -> Tensor:
        """``[d]`` root mean variance σ² diag(C) of each DOF, averaged over runs."""
        var = torch.zeros(self.runs, self.dmp.dof * self.dmp.n_basis, dtype=self.theta.dtype)
        for r, es in enumerate(self.strategies):
            var[r, self.explored.cpu()] = torch.as_tensor(es.sigma**2 * es.sm.variances)
        var = var.to(self.theta.device).reshape(self.runs, self.dmp.dof, -1)
        return var.mean(-1).sqrt().mean(0)

    def _draw(self, rollouts: int, generator: torch.Generator) -> HeldParams:
        """λ = ``rollouts`` samples of each run's strategy, held for the whole roll-out.

        pycma's ``ask`` and ``tell`` change a strategy in place: the update works on a copy
        (pickled as for a checkpoint), so the strategies of the state before it stay intact and
        a failed update is undone like any learner's (:meth:`Learner._snapshot`)."""
        self.strategies = pickle.loads(pickle.dumps(self.strategies))
        for es in self.strategies:
            es.opts["randn"].generator = generator
        x = np.stack([np.asarray(es.ask()) for es in self.strategies])  # [R, λ, n]
        flat = self.theta.reshape(self.runs, -1)
        eps = torch.zeros(
            (self.runs, rollouts, flat.shape[-1]), dtype=flat.dtype, device=flat.device
        )
        x_t = torch.as_tensor(x, dtype=flat.dtype, device=flat.device)
        eps[..., self.explored] = x_t - flat[:, None, self.explored]
        return self.held_constant(eps.reshape(self.runs, rollouts, self.dmp.dof, -1))

    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        flat = self.theta.reshape(self.runs, -1)
        x = flat[:, None] + noise.first_step().reshape(self.runs, self.rollouts, -1)
        x = x[..., self.explored].cpu().numpy()  # [R, λ, n]
        totals = immediate.sum(-1).cpu().numpy()  # [R, λ]
        means = []
        for r, es in enumerate(self.strategies):
            if es._flgtelldone:  # roll-outs this strategy did not ask for: let pycma take them
                es.ask()
            es.tell(list(x[r]), totals[r].tolist(), check_points=False)
            means.append(np.asarray(es.mean))
        new = flat.clone()
        new[:, self.explored] = torch.as_tensor(np.stack(means), dtype=flat.dtype).to(flat)
        sigma = torch.tensor([es.sigma for es in self.strategies], dtype=torch.float64)
        spread = [es.sigma**2 * np.asarray(es.sm.eigenspectrum) for es in self.strategies]
        largest = torch.tensor([float(s.max()) for s in spread], dtype=torch.float64)
        smallest = torch.tensor([float(s.min()) for s in spread], dtype=torch.float64)
        metrics = {
            "learner/std_max": float(largest.sqrt().mean()),
            "learner/std_min": float(smallest.sqrt().mean()),
            "learner/condition": float((largest / smallest).mean()),
            "learner/step_size": float(sigma.mean()),
        }
        return (new - flat).reshape(self.theta.shape), metrics

    def hparams(self) -> dict[str, float | int | str]:
        return {**super().hparams(), "active": int(self.active), "cma": self.cma.__version__}

    def _extra_state(self) -> dict[str, Any]:
        blob = bytearray(pickle.dumps(self.strategies))
        return {"strategies": torch.frombuffer(blob, dtype=torch.uint8).clone()}

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        data = bytes(torch.as_tensor(state["strategies"], dtype=torch.uint8).cpu().numpy())
        strategies = StrategyUnpickler(io.BytesIO(data)).load()
        if len(strategies) != self.runs:
            raise ValueError(
                f"checkpoint has {len(strategies)} pycma runs, learner has {self.runs}"
            )
        self.strategies = strategies
