"""Tuned settings per learner and task: what ``train.py`` and the experiments run by default.

One source: ``torchpi2/settings.json`` (package data), written by the comparison protocol
(``python experiments/tune.py``, ``torchpi2/protocol.py``) and read here; nothing copies its
numbers. For every case (a task, or ``"arm:{d}"`` for the d-DOF arm) and learner it holds the
rows of both selection criteria: ``"final"`` (the lowest final cost, what ``train.py`` runs) and
``"anytime"`` (the best anytime score). A row has the noise std, annealing, reuse, learning rate,
``updates`` (the protocol's budget in updates for that reuse), and ``"task"`` / ``"learner"``
options. PI² has one setting for every d of the arm (the paper's point), so its ``arm:{d}`` rows
are the same. Cases ``"{case} noise {S}"`` hold the rows the protocol chose on the task with
dynamics noise S (``tune.py --dynamics-noise S``), which ``train.py --dynamics-noise S`` runs;
at an S the protocol did not run, the noiseless rows apply. Every setting tried is in
``experiments/results/protocol_{case}.md``.

A d-DOF robot with no tuned row (``--urdf`` of 7 joints) gets the row of the nearest tuned d on
a log scale (10 for 7), announced by a :class:`TunedRowWarning` when the job is built. What
the protocol does not tune is in :data:`HAND` (backprop's step, from a short probe).
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path
from typing import Any

from torchpi2.study.spec import TaskSpec

SETTINGS = Path(__file__).with_name("settings.json")
CRITERIA = ("final", "anytime")

HAND: dict[tuple[str, str], dict[str, Any]] = {
    # backprop: Adam's step α in θ units, from a short probe of α between 1 and 100 (10 runs,
    # seed 0; docs/learners/backprop.md); the other tasks use its default α = 10.
    ("backprop", "arm"): {"learning_rate": 30.0},
}
"""(learner, task) → row, for what the protocol does not tune (learners that do not explore)."""


class TunedRowWarning(UserWarning):
    """A case had no tuned row of its own and got another case's (the nearest tuned d)."""


@cache
def table(path: Path = SETTINGS) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """``{case: {learner: {criterion: row}}}`` of the settings file."""
    return json.loads(path.read_text())


def case(task: str, dof: int | None = None, noise: float = 0.0) -> str:
    """The settings key of a task: ``"arm:10"`` for the 10-DOF arm, ``"viapoint noise 1"`` for
    the via-point with dynamics noise S = 1."""
    key = TaskSpec(task, dof).key
    return key if not noise else f"{key} noise {noise:g}"


def tuned_dofs(learner: str, task: str) -> list[int]:
    """The d of every noiseless ``"{task}:{d}"`` case with a row for ``learner``."""
    specs = [
        TaskSpec.parse(key) for key, rows in table().items() if " " not in key and learner in rows
    ]
    return sorted(s.dof for s in specs if s.name == task and s.dof is not None)


def nearest_dof(dofs: list[int], dof: int | None) -> int:
    """The tuned d nearest ``dof`` on a log scale (the first for ``None``)."""
    d = dof if dof is not None else dofs[0]
    return min(dofs, key=lambda t: (abs(math.log(t / d)), t))


def substitution(learner: str, task: str, dof: int | None) -> str | None:
    """What :func:`tuned` says when ``dof`` has no row of its own and another d's is used, as
    one line (``None`` where the d has its own row or the task none per d)."""
    dofs = tuned_dofs(learner, task)
    if not dofs or dof is None or nearest_dof(dofs, dof) == dof:
        return None
    nearest = nearest_dof(dofs, dof)
    return (
        f"no tuned {learner} row for the {dof}-DOF {task}: using the {nearest}-DOF one (the "
        "nearest tuned d)"
    )


def tuned(
    learner: str,
    task: str,
    dof: int | None = None,
    criterion: str = "final",
    noise: float = 0.0,
) -> dict[str, Any]:
    """The tuned row of ``learner`` on ``task`` (empty if none was tuned).

    A task tuned per d (the arm) takes ``dof``; a d with no row of its own uses the nearest tuned
    d on a log scale (:func:`substitution` words it; :func:`torchpi2.jobs.build` warns with a
    :class:`TunedRowWarning` once the job is built, so a bad value's error stays one line).
    With dynamics ``noise``, the rows tuned at that S where the protocol ran there, else the
    noiseless ones.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    dofs = tuned_dofs(learner, task)
    key = task
    if dofs:
        key = case(task, nearest_dof(dofs, dof))
    noisy = table().get(f"{key} noise {noise:g}", {}).get(learner) if noise else None
    row = (noisy or table().get(key, {}).get(learner, {})).get(criterion)
    if row is None:
        return dict(HAND.get((learner, task), {}))
    return json.loads(json.dumps(row))  # a deep copy


def record(key: str, rows: dict[str, dict[str, dict[str, Any]]], path: Path = SETTINGS) -> None:
    """Write the protocol's rows ``{learner: {criterion: row}}`` of case ``key`` into the
    settings file (the other cases and learners kept), replaced atomically."""
    data = json.loads(path.read_text()) if path.exists() else {}
    data.setdefault(key, {}).update(rows)
    ordered = {k: dict(sorted(v.items())) for k, v in sorted(data.items())}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(ordered, indent=1) + "\n")
    tmp.replace(path)
    table.cache_clear()
