"""Learners: PI² and the paper's comparison algorithms, on one ask/tell base class."""

from torchpi2.learners.backprop import Backprop
from torchpi2.learners.cmaes import CMAES
from torchpi2.learners.core import Candidates, History, NonFiniteCostError, UpdateError
from torchpi2.learners.covariance import AdaptiveLearner, CovarianceLearner
from torchpi2.learners.enac import ENAC
from torchpi2.learners.gpomdp import GPOMDP
from torchpi2.learners.gradient import GradientLearner
from torchpi2.learners.learner import Callback, Learner, Step
from torchpi2.learners.pi2 import PI2
from torchpi2.learners.pi2cma import PI2CMA
from torchpi2.learners.pibb import PIBB
from torchpi2.learners.power import PoWER
from torchpi2.learners.pycma import PyCMA
from torchpi2.learners.reinforce import Reinforce
from torchpi2.learners.sampling import SamplingLearner

LEARNERS: dict[str, type[Learner]] = {
    cls.name: cls
    for cls in (PI2, Reinforce, GPOMDP, ENAC, PoWER, Backprop, PI2CMA, PIBB, CMAES, PyCMA)
}
"""Learner classes by their ``--learner`` name: adding a learner is its file plus its line here."""
EXPLORING = tuple(name for name, cls in LEARNERS.items() if issubclass(cls, SamplingLearner))
"""The learners that explore (ask → roll out → tell); ``backprop`` differentiates instead."""
GRADIENT = tuple(name for name, cls in LEARNERS.items() if issubclass(cls, GradientLearner))
"""The paper's gradient learners (REINFORCE, GPOMDP, eNAC), which PI² is compared against."""
ADAPTIVE = tuple(name for name, cls in LEARNERS.items() if issubclass(cls, AdaptiveLearner))
"""The learners that adapt their own exploration (a covariance), with their one σ₀ (not in the
paper; with 2 roll-outs per update, Figure 1d's, they cannot estimate a covariance); ``pycma``
is the reference CMA-ES itself (``cma``), beside this package's ``cmaes``."""

__all__ = [
    "ADAPTIVE",
    "CMAES",
    "ENAC",
    "EXPLORING",
    "GPOMDP",
    "GRADIENT",
    "LEARNERS",
    "PI2",
    "PI2CMA",
    "PIBB",
    "AdaptiveLearner",
    "Backprop",
    "Callback",
    "Candidates",
    "CovarianceLearner",
    "GradientLearner",
    "History",
    "Learner",
    "NonFiniteCostError",
    "PoWER",
    "PyCMA",
    "Reinforce",
    "SamplingLearner",
    "Step",
    "UpdateError",
]
