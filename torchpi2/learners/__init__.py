"""Learners: PI² and the paper's comparison algorithms, on one ask/tell base class."""

from torchpi2.learners.backprop import Backprop
from torchpi2.learners.base import (
    Callback,
    Exploration,
    History,
    Learner,
    NonFiniteCostError,
    UpdateError,
)
from torchpi2.learners.enac import ENAC
from torchpi2.learners.gpomdp import GPOMDP
from torchpi2.learners.gradient import GradientLearner
from torchpi2.learners.pi2 import PI2
from torchpi2.learners.power import PoWER
from torchpi2.learners.reinforce import Reinforce

LEARNERS: dict[str, type[Learner]] = {
    cls.name: cls for cls in (PI2, Reinforce, GPOMDP, ENAC, PoWER, Backprop)
}
"""Learner classes by their ``--learner`` name."""

__all__ = [
    "ENAC",
    "GPOMDP",
    "LEARNERS",
    "PI2",
    "Backprop",
    "Callback",
    "Exploration",
    "GradientLearner",
    "History",
    "Learner",
    "NonFiniteCostError",
    "PoWER",
    "Reinforce",
    "UpdateError",
]
