"""One comparison protocol for every learner: the same budget, seeds, knobs and selection rule.

Used by ``experiments/tune.py`` (the search and the robustness curves), ``experiments/compare.py``
(Figures 1c, 1d, 2) and ``experiments/arm_table.py`` (Section 5.3), so every table is measured the
same way:

- **Budget**: the same number of roll-outs per run for every setting, the task's
  ``default_updates × default_rollouts`` (:func:`budget_for`). A setting that reuses k of its K
  roll-outs runs only K − k new ones per update after the first, so it gets more updates for the
  same roll-outs (:meth:`Budget.updates`), as the dog's 19 updates = 100 trials do.
- **Knobs** (:func:`grid`): each learner states its own search space
  (:meth:`~torchpi2.learners.Learner.search_space`, beside its class). Every exploring learner
  gets the noise std on a log grid spanning
  three decades and annealing on/off; the off-policy learners (PI², PoWER) also reuse
  k ∈ {0, K/3, K/2}; the gradient learners (REINFORCE, GPOMDP, eNAC) a learning rate, first on a
  grid of 10× steps, then refined in 2× steps around the best (:func:`refine`). A winner on the
  edge of a grid has its grid extended (:func:`extend`) until it is inside or a limit is reached.
  The learners that adapt their own exploration (PI²-CMA, PI^BB, CMA-ES, pycma) keep their one
  initial std on every task (that they need no tuning is what they are for); PI²-CMA and PI^BB
  get their covariance constants,
  :data:`~torchpi2.learners.covariance.ADAPTIVE_KNOBS`, the same grid on every task.
- **Measures** of every setting (:class:`Outcome`): roll-outs until the mean noiseless cost is
  10× and 100× below the start, the final cost after the budget (mean ± sample std over runs)
  and the anytime score (:func:`torchpi2.stats.anytime`: the mean of log10(cost / start) over
  the budget, lower is better).
- **Two selection criteria** (:func:`select`), both among stable settings (no failed update,
  every run ends below its start): the lowest mean final cost after the budget (the one
  ``train.py``'s defaults follow) and the best (lowest) mean anytime score. The search extends
  the grid around both, so neither winner sits on an edge.
- **Seeds**: the search runs 5 runs from seed 1000; the chosen setting is confirmed with 10 runs
  from seed 0 (the figures' seed), as the 1× point of its robustness curve
  (:func:`~torchpi2.search.robustness_all`).
- **A smaller search budget** (where the full one does not fit, the arm): every setting is tried
  with the smaller budget, then each learner's :data:`FINALISTS` best are run again with the full
  budget (:func:`~torchpi2.search.shortlist`), and the selection rule picks among those.
- **One setting across DOFs** (PI² on the d-DOF arm, the paper's point):
  :func:`~torchpi2.search.select_across` picks the setting whose final costs are closest, on
  geometric average over d, to the best of the candidates at each d.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from torchpi2.defaults import tuned
from torchpi2.jobs import TrainConfig, fill_defaults
from torchpi2.learners import LEARNERS
from torchpi2.report import mean_rollouts_to
from torchpi2.stats import anytime, std
from torchpi2.sweep import LOCAL, Engine
from torchpi2.tasks import TASKS

SCALES = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
"""Robustness curve: the main hyper-parameter scaled 1/10 … 10× around its tuned value."""
SEARCH_RUNS, SEARCH_SEED = 5, 1000
CONFIRM_RUNS, CONFIRM_SEED = 10, 0
FINALISTS = 5
"""Settings per learner re-run with the full budget after a search with a smaller one."""
KNOB_NAMES = {
    "covariance_learning_rate": "λ_cov",
    "relative_floor": "relative floor",
    "min_std_fraction": "floor",
}


@dataclass(frozen=True)
class Setting:
    """One point of a learner's grid (``None``: the learner has no such knob)."""

    noise_std: float | None = None
    learning_rate: float | None = None
    anneal: bool = False
    reuse: int = 0
    temperature: float | None = None
    options: tuple[tuple[str, Any], ...] = ()
    """Learner keywords (``(name, value)`` pairs), e.g. an adaptive learner's
    :data:`ADAPTIVE_KNOBS`."""

    def describe(self) -> str:
        """e.g. ``"σ 100, anneal, reuse 5"``."""
        parts = [] if self.noise_std is None else [f"σ {self.noise_std:g}"]
        if self.learning_rate is not None:
            parts.append(f"α {self.learning_rate:g}")
        parts.append("anneal" if self.anneal else "no anneal")
        if self.reuse:
            parts.append(f"reuse {self.reuse}")
        if self.temperature is not None:
            parts.append(f"λ {self.temperature:g}")
        parts += [
            f"{KNOB_NAMES.get(k, k)} {'none' if v is None else f'{v:g}'}" for k, v in self.options
        ]
        return ", ".join(parts)


@dataclass(frozen=True)
class Budget:
    """Roll-outs per run for every setting (``total_rollouts``), and the roll-outs per update K
    (``per_update``)."""

    total_rollouts: int
    per_update: int

    def updates(self, reuse: int) -> int:
        """Updates that fit the budget: K roll-outs at first, then K − reuse per update."""
        return 1 + (self.total_rollouts - self.per_update) // (self.per_update - reuse)


def budget_for(task: str, per_update: int | None = None) -> Budget:
    """The task's budget: ``default_updates × default_rollouts`` roll-outs per run, with
    ``per_update`` (default: the task's) roll-outs per update."""
    cls = TASKS[task]
    k = cls.default_rollouts if per_update is None else per_update
    return Budget(cls.default_updates * cls.default_rollouts, k)


def main_parameter(learner: str) -> str:
    """The knob of the robustness curve: the learning rate of a gradient learner, else the
    noise std."""
    return LEARNERS[learner].knobs[0]


def config(
    learner: str,
    task: str,
    setting: Setting,
    budget: Budget,
    runs: int,
    seed: int,
    dof: int | None = None,
    *,
    noise: float = 0.0,
) -> TrainConfig:
    """The :class:`TrainConfig` of ``setting`` under ``budget``."""
    options = {} if setting.temperature is None else {"reward_temperature": setting.temperature}
    if dof is not None:
        options["dof"] = dof
    return TrainConfig(
        task=task,
        learner=learner,
        updates=budget.updates(setting.reuse),
        rollouts=budget.per_update,
        noise_std=setting.noise_std,
        learning_rate=setting.learning_rate,
        anneal=setting.anneal,
        reuse=setting.reuse,
        runs=runs,
        seed=seed,
        dynamics_noise=noise,
        task_options=options,
        learner_options=dict(setting.options),
        progress=False,
    )


def row(setting: Setting, budget: Budget) -> dict[str, Any]:
    """``setting`` as a row of :data:`torchpi2.defaults.TUNED` (what ``train.py`` then runs)."""
    out: dict[str, Any] = {"noise_std": setting.noise_std, "anneal": setting.anneal}
    if setting.learning_rate is not None:
        out["learning_rate"] = setting.learning_rate
    if setting.reuse:
        out["reuse"] = setting.reuse
    out["updates"] = budget.updates(setting.reuse)
    if setting.temperature is not None:
        out["task"] = {"reward_temperature": setting.temperature}
    if setting.options:
        out["learner"] = dict(setting.options)
    return out


@dataclass
class Outcome:
    """What one setting did: the learning curve and both criteria.

    ``total_rollouts`` is ``[U + 1]`` roll-outs per run so far, ``costs`` ``[U + 1, R]`` the
    noiseless cost per run (initial first), up to the last good update.
    """

    setting: Setting
    total_rollouts: np.ndarray
    costs: np.ndarray
    failure: str | None
    seconds: float

    @property
    def stable(self) -> bool:
        """No failed update, every cost finite, every run ends below its start."""
        finite = bool(np.isfinite(self.costs).all())
        return self.failure is None and finite and bool((self.costs[-1] < self.costs[0]).all())

    def mean_rollouts_to(self, factor: float) -> int | None:
        """Roll-outs until the mean cost is first ``factor``× below its start (``None``: never)."""
        return mean_rollouts_to(self.costs, self.total_rollouts, factor)

    @property
    def final(self) -> float:
        """Mean final cost over runs (``inf`` if unstable)."""
        return float(self.costs[-1].mean()) if self.stable else math.inf

    @property
    def final_std(self) -> float:
        """Sample std of the final cost over runs."""
        return float(std(self.costs[-1]))

    @property
    def anytime(self) -> float:
        """Mean anytime score over runs (:func:`torchpi2.stats.anytime` over the roll-outs the
        setting used; ``inf`` if unstable), lower is better."""
        if not self.stable:
            return math.inf
        return float(anytime(self.costs, self.total_rollouts, int(self.total_rollouts[-1])).mean())

    def speed(self) -> tuple[float, float]:
        """Sort key of the speed criterion: the anytime score, then the final cost."""
        return (self.anytime, self.final)

    def cells(self) -> list[str]:
        """Table cells: roll-outs to 10×, to 100×, final cost mean ± std (or the failure)."""
        if self.failure is not None and self.failure.startswith("fault"):  # not the learner's
            return ["—", "—", "fault (not measured)"]
        if not self.stable:
            why = "diverged" if self.failure or not np.isfinite(self.costs).all() else "worse"
            return ["—", "—", f"unstable ({why})"]
        to10, to100 = self.mean_rollouts_to(10), self.mean_rollouts_to(100)
        return [
            "—" if to10 is None else str(to10),
            "—" if to100 is None else str(to100),
            f"{self.final:.4g} ± {self.final_std:.2g}",
        ]

    def anytime_cell(self) -> str:
        """The anytime score as a table cell (— if unstable)."""
        return f"{self.anytime:.3f}" if self.stable else "—"


def evaluate_all(
    learner: str,
    task: str,
    settings: Sequence[Setting],
    budget: Budget,
    runs: int,
    seed: int,
    dof: int | None = None,
    engine: Engine = LOCAL,
    label: str = "batch",
    *,
    noise: float = 0.0,
) -> list[Outcome]:
    """Learn with each setting for the whole budget, ``runs`` runs as one batch per setting, as
    one batch of trials on ``engine`` (this process by default, or Ray Tune); a trial that fails
    or is stopped early is an unstable outcome."""
    jobs = [(learner, s) for s in settings]
    return evaluate_jobs(
        jobs, task, budget, runs, seed, dof, engine, f"{learner}-{label}", noise=noise
    )


def evaluate_jobs(
    jobs: Sequence[tuple[str, Setting]],
    task: str,
    budget: Budget,
    runs: int,
    seed: int,
    dof: int | None = None,
    engine: Engine = LOCAL,
    label: str = "batch",
    *,
    noise: float = 0.0,
) -> list[Outcome]:
    """:func:`evaluate_all` of ``(learner, setting)`` pairs of several learners, one batch of
    trials on ``engine`` (one Ray experiment, whose start-up is paid once)."""
    configs = [
        config(learner, task, s, budget, runs, seed, dof, noise=noise) for learner, s in jobs
    ]
    results = engine.run(configs, label)
    return [
        Outcome(s, r.total_rollouts, r.costs, None if r.ok else r.status, r.wall_time_s)
        for (_, s), r in zip(jobs, results, strict=True)
    ]


def grid(learner: str, per_update: int) -> list[Setting]:
    """The first grid of ``learner``: its own
    :meth:`~torchpi2.learners.Learner.search_space` (see the module docstring)."""
    points = LEARNERS[learner].search_space(per_update)
    if not points:
        raise ValueError(f"learner {learner!r} does not explore; it has no grid")
    return [Setting(**point) for point in points]


def refine(learner: str, best: Setting) -> list[Setting]:
    """The settings ``learner`` tries around ``best`` (its
    :meth:`~torchpi2.learners.Learner.refine_space`: a gradient learner's learning rate in 2×
    steps, ×1/8 … ×8, at its noise and the neighbouring noises, annealed or not; nothing for
    the other learners)."""
    return [Setting(**point) for point in LEARNERS[learner].refine_space(asdict(best))]


def on_edge(value: float, values: Sequence[float]) -> int:
    """-1 / +1 if ``value`` is the smallest / largest of ``values`` (several), else 0."""
    if len(set(values)) < 2:
        return 0
    return -1 if value == min(values) else 1 if value == max(values) else 0


def extend(best: Setting, name: str, values: Sequence[float]) -> list[Setting]:
    """Two more values of knob ``name`` beyond the edge ``best`` sits on (the grid's last step
    continued), the other knobs as ``best``'s; nothing if ``best`` is inside the grid."""
    side, ordered = on_edge(getattr(best, name), values), sorted(set(values))
    if side == 0:
        return []
    step = ordered[1] / ordered[0] if side < 0 else ordered[-1] / ordered[-2]
    edge = getattr(best, name)
    return [replace(best, **{name: edge * step ** (side * n)}) for n in (1, 2)]


def select(outcomes: Sequence[Outcome]) -> tuple[Outcome, Outcome]:
    """The two selection criteria: (lowest mean final cost, best mean anytime score), both
    among stable settings."""
    by_final = min(outcomes, key=lambda o: o.final)
    by_speed = min(outcomes, key=Outcome.speed)
    return by_final, by_speed


def setting_of(row: dict[str, Any]) -> Setting:
    """The :class:`Setting` of a row of :data:`torchpi2.defaults.TUNED` (:func:`row`'s inverse,
    without the updates)."""
    return Setting(
        row.get("noise_std"),
        row.get("learning_rate"),
        bool(row.get("anneal", False)),
        row.get("reuse", 0),
        row.get("task", {}).get("reward_temperature"),
        tuple(row.get("learner", {}).items()),
    )


def tuned_setting(
    learner: str,
    task: str,
    dof: int | None = None,
    criterion: str = "final",
    noise: float = 0.0,
) -> Setting:
    """The setting ``train.py --task task --learner learner`` runs (the tuned settings, else the
    task's defaults), as a :class:`Setting`; ``criterion="anytime"``: the best anytime score's
    row instead (the final-cost one where the learner has none); ``noise``: the rows tuned with
    that dynamics noise, where there are."""
    row = tuned(learner, task, dof, criterion, noise) if criterion != "final" else {}
    filled = fill_defaults(
        TrainConfig(
            task=task,
            learner=learner,
            dynamics_noise=noise,
            noise_std=row.get("noise_std"),
            learning_rate=row.get("learning_rate"),
            anneal=row.get("anneal"),
            reuse=row.get("reuse", 0 if row else None),
            task_options={**row.get("task", {}), **({} if dof is None else {"dof": dof})},
            learner_options=dict(row.get("learner", {})),
        )
    )
    return Setting(
        filled.noise_std,
        filled.learning_rate,
        bool(filled.anneal),
        filled.reuse or 0,
        filled.task_options.get("reward_temperature"),
        tuple(filled.learner_options.items()),
    )


def criteria_settings(
    learners: Sequence[str],
    task: str,
    dof: int | None = None,
    noise: float = 0.0,
    criteria: Sequence[str] = ("final", "anytime"),
    reuse: int | None = None,
) -> dict[str, tuple[str, Setting]]:
    """Each learner's tuned setting of each criterion (:func:`tuned_setting`), keyed by the
    learner for ``"final"`` and ``"{learner} ({criterion})"`` for another criterion where its
    setting differs: every distinct setting once, as ``(learner, setting)``. ``reuse``: every
    setting's reuse replaced by it (settings tuned at another K)."""
    out: dict[str, tuple[str, Setting]] = {}
    for name in learners:
        for criterion in criteria:
            setting = tuned_setting(name, task, dof, criterion, noise)
            if reuse is not None:
                setting = replace(setting, reuse=reuse)
            if setting not in [s for n, s in out.values() if n == name]:
                out[name if criterion == "final" else f"{name} ({criterion})"] = (name, setting)
    return out
