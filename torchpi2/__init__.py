"""torchpi2: Policy Improvement with Path Integrals on batched DMP roll-outs."""

from torchpi2.dmp import DMP, Rollout
from torchpi2.learners import LEARNERS, PI2, Backprop, Exploration, Learner, NonFiniteCostError
from torchpi2.tasks import TASKS, Reach, Task, ViaPoint

__version__ = "0.1.0"

__all__ = [
    "DMP",
    "LEARNERS",
    "PI2",
    "TASKS",
    "Backprop",
    "Exploration",
    "Learner",
    "NonFiniteCostError",
    "Reach",
    "Rollout",
    "Task",
    "ViaPoint",
    "__version__",
]
