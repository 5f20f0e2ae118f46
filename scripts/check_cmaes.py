"""Check torchpi2's ``cmaes`` against pycma, the reference CMA-ES.

    python scripts/check_cmaes.py                  # sphere and Rosenbrock, 10 and 50 dimensions
    python scripts/check_cmaes.py --dims 10 --functions sphere

For each function and dimension n: evaluations until the best f of a population first reaches
1e-8, for 10 seeds of pycma (``import cma``; default population 4 + ⌊3 ln n⌋, positive
recombination weights only, ``CMA_active=False``, the tutorial's basic algorithm; ``--active``:
active CMA, pycma's default) and for 10 runs of ``torchpi2.learners.CMAES`` learned as one batch
with the same population, start, initial step size and variant (``--active`` for both). Prints
the medians and their ratio; the goal is a ratio within ±20 %. The start is x₀ = 1 for the
sphere and 0 for Rosenbrock, σ₀ = 0.5. :func:`torch_evaluations` also runs the ``pycma``
learner (pycma wrapped as a torchpi2 learner) the same way.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from torchpi2.study.cmaes_check import (
    FUNCTIONS,
    cell,
    population,
    pycma_evaluations,
    torch_evaluations,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--dims", type=int, nargs="+", default=[10, 50], help="dimensions n of the test functions"
    )
    parser.add_argument(
        "--functions",
        nargs="+",
        choices=list(FUNCTIONS),
        default=list(FUNCTIONS),
        help="test functions (default: all)",
    )
    parser.add_argument("--seeds", type=int, default=10, help="runs per function and n")
    parser.add_argument("--max-evals", type=int, default=100_000, help="per run (inf beyond)")
    parser.add_argument(
        "--active",
        action="store_true",
        help="both with active CMA (pycma's and torchpi2's default); else positive weights only",
    )
    parser.add_argument(
        "--learner",
        action="store_true",
        help="also the pycma learner (pycma wrapped as a torchpi2 learner, its runs as a batch)",
    )
    parser.add_argument("--write", metavar="FILE", help="also write the table to FILE")
    args = parser.parse_args()
    header = ["function", "n", "λ", "pycma median (min–max)", "torchpi2 cmaes", "ratio"]
    if args.learner:
        header += ["pycma learner", "cmaes ÷ pycma learner"]
    lines = ["| " + " | ".join([*header, "time"]) + " |", "|" + "---|" * (len(header) + 1)]
    print("\n".join(lines), flush=True)
    for name in args.functions:
        for n in args.dims:
            start = time.perf_counter()
            ref = pycma_evaluations(name, n, args.seeds, args.active, args.max_evals)
            ours = torch_evaluations(
                name, n, args.seeds, max_evals=args.max_evals, active=args.active
            )
            cells = [name, n, population(n), cell(ref), cell(ours)]
            cells.append(f"{np.median(ours) / np.median(ref):.3f}")
            if args.learner:
                wrapped = torch_evaluations(
                    name, n, args.seeds, max_evals=args.max_evals, active=args.active,
                    learner="pycma",
                )  # fmt: skip
                cells += [cell(wrapped), f"{np.median(ours) / np.median(wrapped):.3f}"]
            cells.append(f"{time.perf_counter() - start:.0f} s")
            lines.append("| " + " | ".join(str(c) for c in cells) + " |")
            print(lines[-1], flush=True)
    if args.write:
        variant = "active CMA" if args.active else "positive weights only"
        command = " ".join(["python scripts/check_cmaes.py", *sys.argv[1:]])
        intro = (
            f"`{command}`: {variant}, {args.seeds} seeds, evaluations until f ≤ 1e-8 "
            f"(median, min–max; inf beyond {args.max_evals})."
        )
        Path(args.write).write_text("\n".join([intro, "", *lines]) + "\n")


if __name__ == "__main__":
    main()
