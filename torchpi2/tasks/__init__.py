"""Tasks: the experiments of Section 5 as costs on DMP roll-outs."""

from torchpi2.tasks.arm import Arm
from torchpi2.tasks.base import THETA_SCALE, Task
from torchpi2.tasks.dog import Dog
from torchpi2.tasks.point import Reach, ViaPoint

TASKS: dict[str, type[Task]] = {cls.name: cls for cls in (Arm, Dog, Reach, ViaPoint)}
"""Task classes by their ``--task`` name."""

__all__ = ["TASKS", "THETA_SCALE", "Arm", "Dog", "Reach", "Task", "ViaPoint"]
