"""Learners: PI² and the paper's comparison algorithms, on one ask/tell base class."""

from torchpi2.learners.base import Exploration, Learner, NonFiniteCostError
from torchpi2.learners.pi2 import PI2

LEARNERS: dict[str, type[Learner]] = {cls.name: cls for cls in (PI2,)}
"""Learner classes by their ``--learner`` name."""

__all__ = ["LEARNERS", "PI2", "Exploration", "Learner", "NonFiniteCostError"]
