"""Ray sweeps: Ctrl-C and --ray-resume finish the interrupted protocol; a worker or node fault
is retried and then recorded as a fault, never as the learner's divergence; bad sweep flags are
one line."""

from __future__ import annotations

import argparse
import os
import signal
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from torchpi2 import protocol, sweep, sweep_flags
from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.study.arguments import positive_int
from torchpi2.sweep import Engine, SweepInterrupted, run_trials

CONFIG = TrainConfig(task="viapoint", runs=2, updates=6, progress=False)


def test_a_failed_worker_is_a_fault_and_tables_say_so():
    error = RuntimeError("The actor died unexpectedly before finishing this task.")
    result = sweep._from_ray(
        CONFIG, SimpleNamespace(error=error, metrics_dataframe=None, metrics=None)
    )
    assert result.status == "fault: The actor died unexpectedly before finishing this task."
    outcome = protocol.Outcome(protocol.Setting(10.0), result.total_rollouts, result.costs,
                               result.status, 0.0)  # fmt: skip
    assert outcome.cells() == ["—", "—", "fault (not measured)"]
    assert not outcome.stable  # never selected


def test_machine_errors_in_a_trial_are_faults_and_bad_settings_divergences(monkeypatch):
    def broken(config):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep, "build", broken)
    assert sweep.run_trial(CONFIG).status == "fault: [Errno 28] No space left on device"

    def bad(config):
        raise TrainingError("learner 'enac': enac needs at least 11 roll-outs")

    monkeypatch.setattr(sweep, "build", bad)
    assert sweep.run_trial(CONFIG).status.startswith("diverged: learner 'enac'")


def test_resume_starts_the_batches_the_interrupted_sweep_never_reached(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(sweep, "run_trials", lambda configs, **kw: seen.update(kw) or [])
    engine = Engine(ray=True, storage=str(tmp_path), name="tune_x", resume=True)
    (tmp_path / "tune_x-pi2-batch").mkdir()
    engine.run([], "pi2-batch")
    assert seen["resume"] is True
    engine.run([], "robustness")  # never started before the interrupt: run from its start
    assert seen["resume"] is False and seen["name"] == "tune_x-robustness"


def engine_args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    sweep_flags.add_arguments(parser)
    return parser.parse_args(list(argv))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scheduler", "asha"], "error: --scheduler asha needs --ray"),
        (["--ray", "--ray-dir", "FILE"], "is a file, not a folder"),
        (["--ray-resume", "--ray-dir", "."], "error: --ray-resume: no sweep 'tune' to resume"),
    ],
)
def test_bad_sweep_flags_are_one_line(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "FILE").write_text("a file")
    with pytest.raises(SystemExit) as exit_:
        sweep_flags.engine_from_args(engine_args(*argv), "tune")
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_tune_budget_must_be_positive():
    assert positive_int("3000") == 3000
    for text in ("-5", "0", "abc"):
        with pytest.raises(argparse.ArgumentTypeError, match="must be a positive integer"):
            positive_int(text)


GRID = [TrainConfig(task="viapoint", noise_std=s, runs=2, updates=30) for s in range(5, 45, 5)]
"""Eight short trials on two workers."""


def test_ctrl_c_stops_a_ray_sweep_and_resume_finishes_it(tmp_path, monkeypatch):
    import ray
    from ray import tune

    from torchpi2.ray_board import CurveBoard

    configs, results = [], []

    class Recording(tune.RunConfig):
        def __init__(self, *args, **kwargs):
            configs.append(kwargs)
            super().__init__(*args, **kwargs)

    log_trial_result = CurveBoard.log_trial_result

    def ctrl_c_at_the_first_result(self, iteration, trial, result):
        # Ray Tune's driver loop calls this: Ctrl-C while the first trial runs, the rest waits.
        log_trial_result(self, iteration, trial, result)
        results.append(result)
        if len(results) == 1:
            signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(tune, "RunConfig", Recording)
    monkeypatch.setattr(CurveBoard, "log_trial_result", ctrl_c_at_the_first_result)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    previous = signal.signal(signal.SIGINT, lambda *a: None)  # a stray signal must not end pytest
    try:
        with pytest.raises(SweepInterrupted, match="unfinished; continue with --ray-resume"):
            run_trials(GRID, ray=True, storage=tmp_path, name="cut")
        assert configs[0]["failure_config"].max_failures == sweep.MAX_FAILURES  # retried
        monkeypatch.setattr(CurveBoard, "log_trial_result", log_trial_result)
        resumed = run_trials(GRID, ray=True, storage=tmp_path, name="cut", resume=True)
    finally:
        signal.signal(signal.SIGINT, previous)
        ray.shutdown()
    local = run_trials(GRID)
    assert [r.status for r in resumed] == ["ok"] * len(GRID)
    for a, b in zip(local, resumed, strict=True):
        np.testing.assert_allclose(b.costs[-1], a.costs[-1], rtol=1e-9)


def parent(pid: int) -> int:
    """The parent PID of ``pid`` (0 if it is gone)."""
    try:
        stat = (Path("/proc") / str(pid) / "stat").read_text()
    except OSError:
        return 0
    return int(stat.rsplit(")", 1)[1].split()[1])


def trial_workers() -> list[int]:
    """PIDs of the Ray worker processes running this test's trials (``ray::ImplicitFunc...``):
    descendants of this process only (its Ray session's raylet started them)."""
    me, pids = os.getpid(), []
    for proc in Path("/proc").iterdir():
        try:
            if not proc.name.isdigit() or not (proc / "cmdline").read_bytes().startswith(b"ray::"):
                continue
        except OSError:
            continue
        pid = ancestor = int(proc.name)
        while ancestor > 1 and ancestor != me:
            ancestor = parent(ancestor)
        if ancestor == me and b"ImplicitFunc" in (proc / "cmdline").read_bytes():
            pids.append(pid)
    return pids


def test_a_killed_worker_is_retried_not_recorded_as_divergence(tmp_path, monkeypatch):
    import ray

    from torchpi2.ray_board import CurveBoard

    killed: list[int] = []
    log_trial_result = CurveBoard.log_trial_result

    def kill_workers_at_the_first_result(self, iteration, trial, result):
        log_trial_result(self, iteration, trial, result)
        if not killed:
            killed.extend(trial_workers())
            for pid in killed:
                os.kill(pid, signal.SIGKILL)

    monkeypatch.setattr(CurveBoard, "log_trial_result", kill_workers_at_the_first_result)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        results = run_trials(GRID[:4], ray=True, storage=tmp_path, name="killed")
    finally:
        ray.shutdown()
    assert killed  # the trials' workers were killed while the sweep ran
    statuses = [r.status for r in results]
    assert statuses == ["ok"] * 4, statuses  # retried (FailureConfig), not "diverged"
    for a, b in zip(run_trials(GRID[:4]), results, strict=True):
        np.testing.assert_allclose(b.costs[-1], a.costs[-1], rtol=1e-9)
