#!/usr/bin/env python
"""Peak memory of PI²'s updates in units of one dense ``[R, K, T, d, p]`` exploration tensor:
what ``torchpi2.jobs.WORKING_COPIES`` must cover (each case in a fresh process, float64).

    python scripts/update_memory.py
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys

CASES = (
    ("viapoint", 0, 4000),
    ("reach", 0, 4000),
    ("arm", 2, 2000),
    ("arm", 10, 400),
    ("arm", 50, 100),
)
"""(task, dof (0: the task's), runs): each about 230-290 MiB of dense exploration per update."""


def measure(task: str, dof: int, runs: int) -> None:
    """Print the growth of the peak resident memory over 3 updates, built job excluded."""
    from torchpi2.jobs import WORKING_COPIES, TrainConfig, build, update_bytes

    job = build(
        TrainConfig(task=task, task_options={"dof": dof} if dof else {}, runs=runs, progress=False)
    )
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    for _ in range(3):
        job.learner.update(job.task, job.generator)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    dense = update_bytes(job.config, job.task) / WORKING_COPIES
    print(
        f"{task} d={job.task.dmp.dof} R={runs}: dense exploration {dense / 2**20:.0f} MiB, peak "
        f"growth {(peak - before) / 2**20:.0f} MiB = {(peak - before) / dense:.2f} copies "
        f"(WORKING_COPIES = {WORKING_COPIES})",
        flush=True,
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--case",
        nargs=3,
        metavar=("TASK", "DOF", "RUNS"),
        help="measure one case in this process (how the script runs each of its cases)",
    )
    args = p.parse_args()
    if args.case:
        task, dof, runs = args.case
        measure(task, int(dof), int(runs))
        return
    for case in CASES:
        subprocess.run([sys.executable, __file__, "--case", *map(str, case)], check=True)


if __name__ == "__main__":
    main()
