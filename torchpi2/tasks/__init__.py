"""Tasks: the experiments of Section 5 as costs on DMP roll-outs.

The robot tasks (``arm``, ``dog``, ``gym``) load pytorch-kinematics, yourdfpy, MuJoCo or
Gymnasium, so they are imported on first use: ``TASKS["dog"]`` or ``from torchpi2.tasks import
Dog``.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

from torchpi2.tasks.base import THETA_SCALE, Task
from torchpi2.tasks.point import Reach, ViaPoint

if TYPE_CHECKING:
    from torchpi2.tasks.arm import Arm
    from torchpi2.tasks.dog import Dog
    from torchpi2.tasks.gym import GymTask

_WHERE = {
    "arm": ("torchpi2.tasks.arm", "Arm"),
    "dog": ("torchpi2.tasks.dog", "Dog"),
    "gym": ("torchpi2.tasks.gym", "GymTask"),
    "reach": ("torchpi2.tasks.point", "Reach"),
    "viapoint": ("torchpi2.tasks.point", "ViaPoint"),
}


class TaskRegistry(Mapping[str, type[Task]]):
    """Task classes by their ``--task`` name, each imported when first looked up."""

    def __getitem__(self, name: str) -> type[Task]:
        module, attr = _WHERE[name]
        return getattr(importlib.import_module(module), attr)

    def __contains__(self, name: object) -> bool:
        return name in _WHERE  # without importing the task's module

    def __iter__(self) -> Iterator[str]:
        return iter(_WHERE)

    def __len__(self) -> int:
        return len(_WHERE)


TASKS = TaskRegistry()
"""Task classes by their ``--task`` name."""


def __getattr__(name: str) -> Any:
    if name in ("Arm", "Dog"):
        return TASKS[name.lower()]
    if name == "GymTask":
        return TASKS["gym"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "TASKS",
    "THETA_SCALE",
    "Arm",
    "Dog",
    "GymTask",
    "Reach",
    "Task",
    "TaskRegistry",
    "ViaPoint",
]
