"""The intra-op threads of a run: the rule, --threads, summary.json and --verbose."""

import torch

from torchpi2.jobs import TrainConfig
from torchpi2.threads import CROSSOVER, DEFAULT_THREADS, choose_threads, job_threads, update_values
from torchpi2.training import train


def test_small_updates_get_one_thread_whatever_the_machine():
    for values in (1, 750, CROSSOVER - 1):
        assert choose_threads(values, available=16, cores=16, load=0.0) == 1


def test_large_updates_get_the_idle_cores_within_torchs_default():
    big = CROSSOVER
    assert choose_threads(big, available=2, cores=2, load=1.0) == 2  # only this process runs
    assert choose_threads(big, available=2, cores=2, load=2.0) == 1  # another job has a core
    assert choose_threads(big, available=2, cores=2, load=5.0) == 1  # never below one
    assert choose_threads(big, available=8, cores=16, load=1.0) == 8  # OMP_NUM_THREADS caps it
    assert choose_threads(big, available=16, cores=16, load=4.6) == 12


def test_the_machines_choice_stays_within_the_threads_it_may_use():
    assert job_threads(CROSSOVER - 1, available=8) == 1
    assert job_threads(100 * CROSSOVER, available=1) == 1  # e.g. a user's OMP_NUM_THREADS=1
    assert 1 <= job_threads(100 * CROSSOVER) <= DEFAULT_THREADS


def test_every_default_job_is_below_the_crossover():
    # The paper's tasks with their default runs and roll-outs: [R, K, T, d] of one update.
    for runs, rollouts, steps, dof in ((1, 15, 50, 1), (1, 15, 50, 2), (1, 15, 50, 50)):
        assert update_values(runs, rollouts, steps, dof) < CROSSOVER


def test_threads_flag_is_recorded_and_changes_nothing_learned(tmp_path, capsys):
    before = torch.get_num_threads()
    runs = {}
    for threads in (1, 2):
        config = TrainConfig(
            task="reach",
            updates=4,
            runs=3,
            threads=threads,
            verbose=True,
            progress=False,
            logdir=str(tmp_path),
            plot_every=0,
        )
        runs[threads] = train(config)
        assert runs[threads]["threads"] == threads
        assert f"threads: {threads} (--threads" in capsys.readouterr().out
    assert runs[1]["costs_per_run"] == runs[2]["costs_per_run"]
    assert torch.get_num_threads() == before  # restored after the run


def test_default_run_chooses_one_thread_and_says_why(tmp_path, capsys):
    config = TrainConfig(updates=2, verbose=True, progress=False, logdir=str(tmp_path))
    assert train(config)["threads"] == 1
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("threads: 1 (750 values per update, crossover ")


def test_bad_threads_flag_is_one_line_error(train_cli, tmp_path):
    out = train_cli("--threads", "0", "--logdir", str(tmp_path))
    assert out.returncode == 2
    assert "--threads" in out.stderr and len(out.stderr.strip().splitlines()) == 1
