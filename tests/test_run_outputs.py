"""What a run writes besides its costs: figures, HParams, file permissions, progress lines."""

import io
import os
from pathlib import Path

import pytest
from conftest import python_prints
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData

from torchpi2.callbacks import ProgressBar
from torchpi2.jobs import TrainConfig, build
from torchpi2.logging import HEADLINE_HPARAMS
from torchpi2.training import train

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def hparam_infos(run_dir: Path):
    for path in run_dir.glob("events.out.tfevents.*"):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                if value.tag == "_hparams_/experiment":
                    content = value.metadata.plugin_data.content
                    return list(HParamsPluginData.FromString(content).experiment.hparam_infos)
    raise AssertionError("no HParams experiment written")


def test_hparams_tab_shows_learner_task_and_noise_first(tmp_path):
    result = train(TrainConfig(updates=2, progress=False, plot_every=0, logdir=str(tmp_path)))
    infos = sorted(hparam_infos(Path(result["run_dir"])), key=lambda info: info.name)
    # TensorBoard sorts by name and ticks the first five.
    assert [info.display_name for info in infos[:5]] == list(HEADLINE_HPARAMS)
    assert {info.display_name for info in infos} >= {"anneal", "dof", "seed", "reuse"}


def test_plot_every_zero_draws_no_figure(tmp_path):
    result = train(TrainConfig(updates=3, progress=False, plot_every=0, logdir=str(tmp_path)))
    events = EventAccumulator(result["run_dir"], size_guidance={"images": 0})
    events.Reload()
    assert events.Tags()["images"] == []
    assert [e.step for e in events.Scalars("charts/noiseless_cost")] == [0, 1, 2, 3]


def test_summary_and_checkpoint_are_readable_by_others(tmp_path, umask_022):
    save = tmp_path / "ck.pt"
    result = train(
        TrainConfig(updates=2, progress=False, plot_every=0, logdir=str(tmp_path), save=str(save))
    )
    summary = Path(result["run_dir"]) / "summary.json"
    events = next(Path(result["run_dir"]).glob("events.out.tfevents.*"))
    assert oct(summary.stat().st_mode & 0o777) == oct(events.stat().st_mode & 0o777) == "0o644"
    assert oct(save.stat().st_mode & 0o777) == "0o644"


def test_progress_off_a_terminal_is_one_line_per_tenth(tmp_path):
    job = build(TrainConfig(updates=20, progress=False))
    stream = io.StringIO()  # not a terminal
    bar = ProgressBar(job, stream=stream)
    assert bar.bar is None
    job.learn(callbacks=[bar])
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[0].startswith("pi2 viapoint: update 2/20, cost ")
    assert lines[-1].startswith("pi2 viapoint: update 20/20, cost ")
    assert lines[-1].endswith(" s of learning")


def test_help_reads_every_task_without_loading_robot_plot_or_simulator_libraries():
    code = (
        "import contextlib, io, sys; from torchpi2.cli import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):\n"
        "    main(['--help'])\n"
        "print('--urdf' in out.getvalue() and '--env' in out.getvalue())\n"
        "print(sorted(m for m in ('matplotlib', 'mujoco', 'yourdfpy', 'trimesh', "
        "'pytorch_kinematics', 'gymnasium', 'ray', 'scipy.stats') if m in sys.modules))"
    )
    out = python_prints(code)
    # the arm's and gym's options are in the help, their libraries load only for a run
    assert out.split() == ["True", "[]"]


def test_a_run_imports_only_what_it_needs(tmp_path):
    code = (
        "import sys; from torchpi2.jobs import TrainConfig; from torchpi2.training import train; "
        f"train(TrainConfig(updates=2, plot_every=0, progress=False, logdir={str(tmp_path)!r})); "
        "print(sorted(m for m in ('matplotlib', 'mujoco', 'yourdfpy', 'ray', 'sympy', "
        "'pytorch_kinematics', 'scipy.stats') if m in sys.modules))"
    )
    out = python_prints(code)
    assert out.strip() == "[]"  # the via-point task needs no plot, robot or sweep library


def test_every_name_torchpi2_robots_exports_resolves_on_first_use():
    code = (
        "import sys, torchpi2.robots as r; loaded = 'pytorch_kinematics' in sys.modules; "
        "print(loaded, all(getattr(r, n).__name__ == n for n in r.__all__), "
        "sorted(r.__all__) == sorted(r._HOMES))"
    )
    out = python_prints(code)
    assert out.split() == ["False", "True", "True"]
