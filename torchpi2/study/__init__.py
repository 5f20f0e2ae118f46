"""What the experiments share: the task specs, the runners and the tables they reuse.

The scripts under ``experiments/`` and ``scripts/`` are thin: they parse their flags and call
these modules; the tests import them from here. Nothing in the rest of the package imports a
study module except :mod:`torchpi2.study.spec` (the settings keys of :mod:`torchpi2.defaults`).

- :mod:`~torchpi2.study.spec`: :class:`~torchpi2.study.spec.TaskSpec` (a task and its DOFs,
  ``"arm:10"``) and the groups of learners the studies compare.
- :mod:`~torchpi2.study.tuning` and :mod:`~torchpi2.study.tune_report`: the steps of the
  comparison protocol's tuning (``experiments/tune.py``) and its report.
- :mod:`~torchpi2.study.dog`: learning the robot-dog jump and measuring its outcome.
- :mod:`~torchpi2.study.claims`: PI² against the paper's gradient learners (the README summary).
- :mod:`~torchpi2.study.cmaes_check`: evaluations of CMA-ES on test functions, against pycma.
- :mod:`~torchpi2.study.make_urdf`: the command line that writes the shipped URDFs.
- :mod:`~torchpi2.study.arguments` and :mod:`~torchpi2.study.timing`: argparse types and the
  benchmarks' timer.

This package imports nothing at import time, so :mod:`torchpi2.defaults` can use its specs.
"""
