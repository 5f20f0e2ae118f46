"""Metric sinks: TensorBoard, in-memory (for tests and scripts), and a fan-out to several.

A sink is anything with ``log_scalars(scalars, step)``; the richer :class:`Logger` interface adds
figures, images, text and the hyper-parameters. Tags are grouped as in CleanRL: ``charts/...``
(costs, exploration), ``time/...`` (throughput), ``learner/...`` (learner-specific values).
This module imports nothing else from torchpi2 but :mod:`torchpi2.stats` (numpy and scipy only).
"""

from __future__ import annotations

import math
import sys
import threading
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np


class Logger(Protocol):
    """What the training loop writes to."""

    def log_scalars(self, scalars: dict[str, float], step: int) -> None: ...
    def log_figure(self, tag: str, figure: Any, step: int) -> None: ...
    def log_image(self, tag: str, image: np.ndarray, step: int) -> None: ...
    def log_text(self, tag: str, text: str, step: int = 0) -> None: ...
    def log_hparams(self, hparams: dict[str, Any], metrics: dict[str, float]) -> None: ...
    def log_layout(self, layout: dict[str, dict[str, list[Any]]]) -> None: ...
    def close(self) -> None: ...


class MemoryLogger:
    """Keeps everything in lists: ``scalars[tag] = [(step, value), ...]``."""

    def __init__(self) -> None:
        self.scalars: dict[str, list[tuple[int, float]]] = defaultdict(list)
        self.figures: dict[str, list[int]] = defaultdict(list)
        self.texts: dict[str, str] = {}
        self.hparams: dict[str, Any] = {}

    def log_scalars(self, scalars: dict[str, float], step: int) -> None:
        for tag, value in scalars.items():
            self.scalars[tag].append((step, float(value)))

    def log_figure(self, tag: str, figure: Any, step: int) -> None:
        self.figures[tag].append(step)
        _close(figure)

    def log_image(self, tag: str, image: np.ndarray, step: int) -> None:
        self.figures[tag].append(step)

    def log_text(self, tag: str, text: str, step: int = 0) -> None:
        self.texts[tag] = text

    def log_hparams(self, hparams: dict[str, Any], metrics: dict[str, float]) -> None:
        self.hparams = {**hparams, **metrics}

    def log_layout(self, layout: dict[str, dict[str, list[Any]]]) -> None:
        self.layout = layout

    def close(self) -> None:
        """Nothing to release."""


LOG10_TAGS = ("charts/noiseless_cost", "charts/rollout_cost_mean")
"""Costs also written as ``log10`` (``charts/log10_noiseless_cost``, ...): learning curves span
six decades, which TensorBoard's linear axis shows as flat zeros once a run has converged."""


class TensorBoardLogger:
    """Writes TensorBoard event files under ``logdir``; the costs of :data:`LOG10_TAGS` also as
    their ``log10`` (non-positive costs are skipped there).

    TensorBoard is a view of the run, not part of its result: the first error writing it (a
    full disk, a removed folder) is one warning line on stderr, and every later call does
    nothing, so learning and checkpoints go on. The event writer's background thread re-raises
    such an error after storing it for the next call; its traceback is not printed.
    """

    def __init__(self, logdir: str | Path) -> None:
        self.logdir = Path(logdir)
        self.failed: str | None = None
        self.writer: Any = None
        _quiet_event_threads()

        def open_writer() -> None:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(self.logdir))

        self._guard(open_writer)

    def _guard(self, write: Callable[[], None]) -> None:
        """Run ``write`` unless a write failed before; a failure is one warning line."""
        if self.failed is not None:
            return
        try:
            write()
        except Exception as err:  # OSError, or what the writer's thread stored
            self.failed = " ".join(str(err).split())[:200] or type(err).__name__
            print(
                f"warning: TensorBoard logging to {self.logdir} stopped: {self.failed}; "
                "learning and checkpoints go on",
                file=sys.stderr,
            )

    def log_scalars(self, scalars: dict[str, float], step: int) -> None:
        def write() -> None:
            for tag, value in scalars.items():
                self.writer.add_scalar(tag, float(value), step)
                if tag in LOG10_TAGS and float(value) > 0:
                    log_tag = tag.replace("charts/", "charts/log10_", 1)
                    self.writer.add_scalar(log_tag, math.log10(float(value)), step)

        self._guard(write)

    def log_figure(self, tag: str, figure: Any, step: int) -> None:
        if self.failed is not None:
            _close(figure)
        self._guard(lambda: self.writer.add_figure(tag, figure, step, close=True))

    def log_image(self, tag: str, image: np.ndarray, step: int) -> None:
        self._guard(lambda: self.writer.add_image(tag, image, step, dataformats="HWC"))

    def log_text(self, tag: str, text: str, step: int = 0) -> None:
        self._guard(lambda: self.writer.add_text(tag, text, step))

    def log_layout(self, layout: dict[str, dict[str, list[Any]]]) -> None:
        """A Custom Scalars layout (``SummaryWriter.add_custom_scalars``)."""
        self._guard(lambda: self.writer.add_custom_scalars(layout))

    def log_hparams(self, hparams: dict[str, Any], metrics: dict[str, float]) -> None:
        """The HParams tab's entry of this run (as ``SummaryWriter.add_hparams``), with the
        :data:`HEADLINE_HPARAMS` among the five columns TensorBoard shows by default.

        TensorBoard sorts the hyper-parameters by name and ticks the first five: each gets an
        internal name that sorts the headline ones first and its own name as display name.
        """
        from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData
        from torch.utils.tensorboard.summary import hparams as hparams_summaries

        names = {key: hparam_sort_name(key) for key in hparams}
        clean = {
            names[k]: v if isinstance(v, (int, float, str)) and not isinstance(v, bool) else str(v)
            for k, v in hparams.items()
        }

        def write() -> None:
            experiment, start, end = hparams_summaries(clean, metrics)
            value = experiment.value[0]
            data = HParamsPluginData.FromString(value.metadata.plugin_data.content)
            shown = {name: key for key, name in names.items()}
            for info in data.experiment.hparam_infos:
                info.display_name = shown[info.name]
            value.metadata.plugin_data.content = data.SerializeToString()
            writer = self.writer._get_file_writer()
            for summary in (experiment, start, end):
                writer.add_summary(summary)
            for tag, number in metrics.items():
                self.writer.add_scalar(tag, number)

        self._guard(write)

    def close(self) -> None:
        def close() -> None:
            self.writer.flush()
            self.writer.close()

        self._guard(close)


def _quiet_event_threads() -> None:
    """Do not print the traceback of TensorBoard's event-writer thread (its error is raised
    again in the main thread, where :class:`TensorBoardLogger` reports it in one line)."""
    previous = threading.excepthook
    if getattr(previous, "torchpi2", False):
        return

    def hook(args: threading.ExceptHookArgs) -> None:
        if type(args.thread).__name__ != "_AsyncWriterThread":
            previous(args)

    hook.torchpi2 = True  # type: ignore[attr-defined]
    threading.excepthook = hook


class MultiLogger:
    """Sends every call to each of several loggers."""

    def __init__(self, *loggers: Logger) -> None:
        self.loggers = loggers

    def log_scalars(self, scalars: dict[str, float], step: int) -> None:
        for logger in self.loggers:
            logger.log_scalars(scalars, step)

    def log_figure(self, tag: str, figure: Any, step: int) -> None:
        for logger in self.loggers:
            logger.log_figure(tag, figure, step)

    def log_image(self, tag: str, image: np.ndarray, step: int) -> None:
        for logger in self.loggers:
            logger.log_image(tag, image, step)

    def log_text(self, tag: str, text: str, step: int = 0) -> None:
        for logger in self.loggers:
            logger.log_text(tag, text, step)

    def log_hparams(self, hparams: dict[str, Any], metrics: dict[str, float]) -> None:
        for logger in self.loggers:
            logger.log_hparams(hparams, metrics)

    def log_layout(self, layout: dict[str, dict[str, list[Any]]]) -> None:
        for logger in self.loggers:
            logger.log_layout(layout)

    def close(self) -> None:
        for logger in self.loggers:
            logger.close()


BAND_LAYOUT = {
    "torchpi2": {
        "noiseless cost: mean and its 95 % interval over runs, per update": [
            "Margin",
            ["charts/noiseless_cost", "band/noiseless_cost_low", "band/noiseless_cost_high"],
        ],
        "noiseless cost: min / mean / max over runs, per update": [
            "Multiline",
            ["band/noiseless_cost_min", "charts/noiseless_cost", "band/noiseless_cost_max"],
        ],
        "noiseless cost against roll-outs per run (the paper's x-axis)": [
            "Margin",
            [
                "by_rollouts/noiseless_cost",
                "by_rollouts/noiseless_cost_low",
                "by_rollouts/noiseless_cost_high",
            ],
        ],
        "log10 noiseless cost against roll-outs per run": [
            "Multiline",
            ["by_rollouts/log10_noiseless_cost"],
        ],
    }
}
"""The Custom Scalars tab of a run: the cost with its band, per update and per roll-out."""


def band_scalars(cost: np.ndarray, rollouts: int) -> dict[str, dict[str, float]]:
    """The band tags of a noiseless cost ``[R]``: ``{"update": {...}, "rollouts": {...}}``,
    the scalars to log at the update's step and at the roll-outs' step. The interval is the
    t-interval of the mean over runs (the mean itself where there is one run, which needs no
    SciPy: a one-run job, the default, does not import it)."""
    c = np.asarray(cost, dtype=float)
    if c.size == 1:
        mean = low = high = float(c[0])
    else:
        from torchpi2.stats import band

        mean, low, high = (float(x[0]) for x in band(c[None]))
    update = {
        "band/noiseless_cost_low": low,
        "band/noiseless_cost_high": high,
        "band/noiseless_cost_min": float(c.min()),
        "band/noiseless_cost_max": float(c.max()),
    }
    by = {
        "by_rollouts/noiseless_cost": mean,
        "by_rollouts/noiseless_cost_low": low,
        "by_rollouts/noiseless_cost_high": high,
    }
    if mean > 0:
        by["by_rollouts/log10_noiseless_cost"] = math.log10(mean)
    return {"update": update, "rollouts": by}


HEADLINE_HPARAMS = ("learner", "task", "noise_std", "rollouts", "updates")
"""The hyper-parameters TensorBoard's HParams tab shows by default (it shows five)."""


def hparam_sort_name(key: str) -> str:
    """The name ``key`` is written under: ``0.k.key`` for the k-th of :data:`HEADLINE_HPARAMS`
    (sorting before every other name), else ``key``."""
    if key in HEADLINE_HPARAMS:
        return f"0.{HEADLINE_HPARAMS.index(key)}.{key}"
    return key


def hparams_markdown(hparams: dict[str, Any]) -> str:
    """The hyper-parameters as a two-column markdown table."""
    rows = "\n".join(f"|{key}|{value}|" for key, value in hparams.items())
    return f"|param|value|\n|-|-|\n{rows}"


def _close(figure: Any) -> None:
    import matplotlib.pyplot as plt

    plt.close(figure)
