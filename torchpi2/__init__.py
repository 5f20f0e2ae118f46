"""torchpi2: Policy Improvement with Path Integrals on batched DMP roll-outs.

The pieces: :mod:`torchpi2.dmp` (DMPs), :mod:`torchpi2.learners` (PI² and the comparison
learners), :mod:`torchpi2.tasks` (the paper's tasks), :mod:`torchpi2.robots` (URDFs, kinematics,
MuJoCo), :mod:`torchpi2.jobs` (config → job → learning loop), :mod:`torchpi2.training` (a
command-line run with logs and checkpoints).
"""

from torchpi2.dmp import DMP, Trajectory
from torchpi2.jobs import Job, TrainConfig, build
from torchpi2.learners import (
    LEARNERS,
    PI2,
    Backprop,
    Callback,
    Candidates,
    History,
    Learner,
    NonFiniteCostError,
)
from torchpi2.tasks import TASKS, Reach, Task, ViaPoint

__version__ = "0.1.0"

__all__ = [
    "DMP",
    "LEARNERS",
    "PI2",
    "TASKS",
    "Backprop",
    "Callback",
    "Candidates",
    "History",
    "Job",
    "Learner",
    "NonFiniteCostError",
    "Reach",
    "Task",
    "TrainConfig",
    "Trajectory",
    "ViaPoint",
    "__version__",
    "build",
]
