"""Task specs: the tasks the studies compare on.

A :class:`TaskSpec` is a task of :data:`torchpi2.tasks.TASKS` and, for a robot with a choice of
DOFs, its d: the one place where the ``"arm:10"`` keys of ``torchpi2/settings.json`` and of the
experiments' ``--tasks`` flags, and the ``arm_10`` of their file names, are made and read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from torchpi2.tasks.base import Task


@dataclass(frozen=True)
class TaskSpec:
    """A task by its ``--task`` name and, for a robot with a choice of DOFs, its ``dof``.

    ``TaskSpec("arm", 10)`` is the 10-DOF arm: key ``"arm:10"``, label ``"arm_10"``;
    ``TaskSpec("reach")`` is the task with its own DOFs: key and label ``"reach"``.
    """

    name: str
    dof: int | None = None

    @classmethod
    def parse(cls, key: str) -> TaskSpec:
        """The spec of a key, ``"arm:10"`` or ``"reach"`` (the inverse of :attr:`key`)."""
        name, colon, dof = key.partition(":")
        if not colon:
            return cls(name)
        if not (name and dof.isdigit() and int(dof) > 0):
            raise ValueError(
                f"a task key is NAME or NAME:DOF with DOF a positive integer, got {key!r}"
            )
        return cls(name, int(dof))

    @property
    def key(self) -> str:
        """``"arm:10"``: the settings file's case and the experiments' ``--tasks`` choice."""
        return self.name if self.dof is None else f"{self.name}:{self.dof}"

    @property
    def label(self) -> str:
        """``"arm_10"``: the key as it appears in file names."""
        return self.name if self.dof is None else f"{self.name}_{self.dof}"

    def build(self) -> Task:
        """The task itself, ``TASKS[name](dof=dof)``."""
        from torchpi2.tasks import TASKS

        return TASKS[self.name](**({} if self.dof is None else {"dof": self.dof}))

    def __str__(self) -> str:
        return self.key
