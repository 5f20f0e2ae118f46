"""How many intra-op threads torch uses for a job, chosen from the size of one update.

torch starts with one intra-op thread per physical core. An update of the paper's tasks is a few
hundred small tensor operations; below about :data:`CROSSOVER` values per ``[R, K, T, d]`` tensor
a second thread only adds the cost of waking it (and waiting for a core a busy machine does not
have), and the same seed then gives the same bit-identical result several times slower
(``scripts/benchmark.py`` prints 1 against 2 threads per size). Above it the work per operation
is large enough to share, as long as the machine has cores to spare.

The rule is :func:`choose_threads`, a pure function of its inputs so that it can be tested;
:func:`job_threads` feeds it this machine's numbers.
"""

from __future__ import annotations

import os

import torch

CROSSOVER = 50_000
"""Values of one ``[R, K, T, d]`` tensor of an update (R runs, K roll-outs, T steps, d DOFs) from
which a second thread can pay, set from the thread table of ``scripts/benchmark.py``
(``experiments/results/benchmark_threads.md``) on an idle 2-core machine: a second thread was
slower on every job up to 37 500 values (every default job has at most 1 500) and within 1 % of
one or faster from 75 000 on. On a busy machine a second thread waits for a core, hence the load
in :func:`choose_threads`."""


def update_values(runs: int, rollouts: int, steps: int, dof: int) -> int:
    """Values of one ``[R, K, T, d]`` tensor of an update: the size :data:`CROSSOVER` is in."""
    return runs * rollouts * steps * dof


def choose_threads(values: int, available: int, cores: int, load: float) -> int:
    """The intra-op threads for an update of ``values`` (see :func:`update_values`).

    One below :data:`CROSSOVER`; above it, as many as the cores other processes leave idle
    (``cores`` minus the ``load`` average beyond this process's own 1), at least 1 and at most
    ``available`` (torch's default, which ``OMP_NUM_THREADS`` sets).

    Args:
        values: size of the update's ``[R, K, T, d]`` tensors.
        available: the most threads to use (``torch.get_num_threads()`` at start-up).
        cores: CPU cores of the machine.
        load: the 1-minute load average, this process included.
    """
    if values < CROSSOVER:
        return 1
    idle = cores - max(0.0, load - 1.0)
    return max(1, min(available, int(idle + 0.5)))


def job_threads(values: int, available: int | None = None) -> int:
    """:func:`choose_threads` with this machine's cores and load, and at most ``available``
    threads (default: torch's default, :data:`DEFAULT_THREADS`)."""
    try:
        load = os.getloadavg()[0]
    except OSError:  # pragma: no cover - not on Linux or macOS
        load = 0.0
    most = DEFAULT_THREADS if available is None else available
    return choose_threads(values, most, os.cpu_count() or 1, load)


DEFAULT_THREADS = torch.get_num_threads()
"""torch's intra-op threads when torchpi2 was imported (one per core, or ``OMP_NUM_THREADS``)."""
