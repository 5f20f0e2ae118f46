"""The README and the documentation site: every code block runs, the site builds strictly, the
flag reference and the tag list match the program, and no results table is retyped.

A fenced ``bash`` or ``python`` block is run in an empty folder holding links to ``train.py``,
``urdf/``, ``experiments/``, ``scripts/`` and ``tests/``. The comment line just before a block
changes that:
``<!-- test: long -->`` (not run) or ``<!-- test: args FLAGS -->`` (FLAGS appended to every
``train.py`` command of the block). The README's set-up commands are CI's (``test_readme.py``).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
RESULTS = ROOT / "experiments" / "results"
TRAIN = re.compile(r"(python train\.py|python -m torchpi2(?! export)|torchpi2-train)([^&|;\n]*)")
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.M | re.S)
DIRECTIVE = re.compile(r"<!-- test: (long|args (.*?)) -->\s*$")
SETUP = ("pip install torch==2.13.0", "pip install -e '.[")


@dataclass
class Block:
    page: Path
    line: int
    language: str
    code: str
    directive: str | None

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a page with the directive just before each."""
    text = page.read_text()
    found = []
    for match in FENCE.finditer(text):
        before = text[: match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        directive = DIRECTIVE.search(before)
        found.append(
            Block(
                page,
                text[: match.start()].count("\n") + 1,
                match.group(1),
                match.group(2),
                directive.group(1) if directive else None,
            )
        )
    return found


def runnable() -> list[Block]:
    chosen = []
    for page in PAGES:
        for block in blocks(page):
            if block.language not in ("bash", "python") or block.directive == "long":
                continue
            if block.language == "bash" and block.code.lstrip().startswith(SETUP):
                continue  # the set-up commands CI runs verbatim (test_readme.py)
            chosen.append(block)
    return chosen


def with_args(code: str, directive: str | None) -> str:
    """The block's shell code without comments, each ``train.py`` command given the directive's
    flags that it does not set itself (``args --updates 3`` shortens a run, never a resume)."""
    code = re.sub(r"\s+#.*$", "", code.replace("\\\n", " "), flags=re.M)
    if not (directive and directive.startswith("args ")):
        return code
    extra = re.findall(r"(--[\w-]+)((?:\s+[^-\s]\S*)*)", directive.removeprefix("args "))

    def add(match: re.Match[str]) -> str:
        given = match.group(2).rstrip()
        missing = "".join(f" {flag}{value}" for flag, value in extra if flag not in given.split())
        return f"{match.group(1)}{given}{missing} "

    return TRAIN.sub(add, code)


@pytest.fixture
def sandbox(tmp_path: Path) -> Path:
    return make_sandbox(tmp_path / "sandbox")


def environment() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    return env


def run_in(folder: Path, command: list[str]) -> subprocess.CompletedProcess[str]:
    """``command`` in ``folder`` as a user would run it: no terminal, no input."""
    return subprocess.run(
        command,
        cwd=folder,
        env=environment(),
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )


def command_of(block: Block) -> list[str]:
    if block.language == "python":
        return [sys.executable, "-c", block.code]
    return ["bash", "-e", "-c", with_args(block.code, block.directive)]


def make_sandbox(folder: Path) -> Path:
    """An empty folder with links to what the examples use from the checkout."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("train.py", "urdf", "experiments", "scripts", "tests"):
        (folder / name).symlink_to(ROOT / name)
    return folder


@pytest.fixture(scope="module")
def block_runs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """The selected blocks, run side by side (one per core; each is mostly the start-up of its
    own processes), each in a sandbox of its own: their results by block name."""
    chosen = [
        item.callspec.params["block"]
        for item in request.session.items
        if item.originalname == "test_code_block_runs"
    ]
    root = tmp_path_factory.mktemp("blocks")

    def run(number_block: tuple[int, Block]) -> tuple[str, subprocess.CompletedProcess[str]]:
        number, block = number_block
        return block.name, run_in(make_sandbox(root / str(number)), command_of(block))

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        return dict(pool.map(run, enumerate(chosen)))


@pytest.mark.parametrize("block", runnable(), ids=lambda b: b.name)
def test_code_block_runs(block: Block, block_runs) -> None:
    done = block_runs[block.name]
    assert done.returncode == 0, (
        f"{block.name} failed:\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    )
    if block.language == "python":
        assert done.stdout.strip(), f"{block.name} prints nothing"


def test_directives_are_known_and_placed_before_blocks() -> None:
    for page in PAGES:
        lines = page.read_text().splitlines()
        for number, line in enumerate(lines):
            if not line.startswith("<!-- test:"):
                continue
            assert DIRECTIVE.search(line), f"{page}:{number + 1}: unknown directive {line!r}"
            following = lines[number + 1] if number + 1 < len(lines) else ""
            assert following.startswith("```"), f"{page}:{number + 1}: no code block follows"


def test_args_directive_sets_what_each_train_command_leaves_unset() -> None:
    code = with_args(
        "python train.py --task dog \\\n  --runs 2  # a comment\npython -m torchpi2 --updates 9\n",
        "args --updates 3 --no-progress",
    )
    assert "--runs 2 --updates 3 --no-progress" in code
    assert "--updates 9 --no-progress" in code and "comment" not in code


def normalised(line: str) -> str:
    line = re.sub(r"\d+\.\d s\)", "T s)", line)
    return re.sub(r"__\d{8}-\d{6}", "__TIME", line)


def quickstart_lines() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start.*?```text\n(.*?)```", text, re.S).group(1)
    return block.strip().splitlines()


def test_quickstart_output_is_what_the_program_prints(sandbox: Path) -> None:
    done = run_in(sandbox, [sys.executable, "train.py"])
    assert done.returncode == 0, done.stderr
    printed = [normalised(line) for line in done.stdout.strip().splitlines()[-2:]]
    assert printed == [normalised(line) for line in quickstart_lines()]
    docs = (ROOT / "docs" / "quickstart-output.txt").read_text().strip().splitlines()[1:-1]
    assert docs == quickstart_lines(), "docs/quickstart-output.txt differs from the README"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("mkdocs", path=str(Path(sys.executable).parent)) is None:
        pytest.skip("mkdocs is not installed (the docs extra)")
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        env=dict(environment(), NO_MKDOCS_2_WARNING="1"),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-4000:]}"
    return out


def test_site_builds_strictly_with_every_page(site: Path) -> None:
    for page in (ROOT / "docs").rglob("*.md"):
        relative = page.relative_to(ROOT / "docs").with_suffix("")
        built = site / relative / "index.html" if relative.name != "index" else site / "index.html"
        assert built.exists(), f"{page} was not built"


def test_flag_reference_lists_every_flag_of_the_parser(site: Path) -> None:
    from torchpi2.cli import parser

    html = (site / "cli" / "index.html").read_text()
    flags = {s for a in parser()._actions for s in a.option_strings if s.startswith("--")}
    flags.discard("--help")
    missing = {f for f in flags if f"<code>{f}</code>" not in html}
    assert not missing, f"flags missing from the generated reference: {sorted(missing)}"


def test_api_reference_documents_the_public_classes(site: Path) -> None:
    html = (site / "api" / "index.html").read_text()
    for name in (
        "jobs.TrainConfig",
        "learners.Learner",
        "tasks.Task",
        "learners.Callback",
        "learners.History",
        "held.HeldParams",
    ):
        assert f'id="torchpi2.{name}"' in html, f"{name} is not in the API reference"


def result_rows() -> dict[str, Path]:
    """Every data row of a results table, by its text."""
    rows = {}
    for path in RESULTS.rglob("*.md"):
        for line in path.read_text().splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            numbers = any(re.search(r"\d", c) for c in cells[1:])
            if line.startswith("|") and len(cells) > 2 and numbers and set(line) > set("|-: "):
                rows[line.strip()] = path
    return rows


def test_no_results_table_is_retyped() -> None:
    rows = result_rows()
    for page in PAGES:
        for number, line in enumerate(page.read_text().splitlines(), 1):
            assert line.strip() not in rows, (
                f"{page.relative_to(ROOT)}:{number} retypes a row of "
                f"{rows[line.strip()].relative_to(ROOT)}; include the file instead"
            )


def test_readme_summary_is_generated_from_the_results() -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "summary.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr


def test_summary_verdicts_separate_only_where_the_intervals_do() -> None:
    from torchpi2.stats import summarise
    from torchpi2.study.claims import against_gradient

    rng = np.random.default_rng(0)

    def learner(final: float, to10: int) -> dict:
        """30 runs: 100 at the start, 10× lower after ``to10`` roll-outs, then ``final``."""
        rollouts = np.array([0, to10, 100])
        costs = np.stack([np.full(30, 100.0), np.full(30, 9.0), final * rng.uniform(0.9, 1.1, 30)])
        return summarise(costs, rollouts, 100)

    clear = {"pi2": learner(1.0, 20), "reinforce": learner(3.0, 60), "enac": learner(2.0, 80)}
    lower, faster, finals, speed = against_gradient(clear)
    assert (lower, faster) == ("lower", "faster") and "vs enac" in finals and "reinforce's" in speed
    close = {"pi2": learner(1.0, 20), "reinforce": learner(1.01, 20)}
    assert against_gradient(close)[:2] == ("within noise", "within noise")


def test_readme_is_short_and_has_what_a_newcomer_looks_for() -> None:
    text = (ROOT / "README.md").read_text()
    assert len(text.encode()) <= 15_000
    for heading in ("Quick start", "Results", "Your own robot", "TensorBoard", "Tests", "Layout"):
        assert f"## {heading}" in text
    for name in ("LICENSE", "CITATION.cff", "CHANGELOG.md"):
        assert (ROOT / name).exists()


@pytest.mark.parametrize("learner", ["pi2", "enac", "pibb"])
def test_every_tensorboard_tag_a_run_writes_is_documented(learner: str, tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    flags = ["--learner", learner, "--updates", "3", "--logdir", str(tmp_path), "--no-progress"]
    done = subprocess.run(
        [sys.executable, str(ROOT / "train.py"), *flags],
        env=environment(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    (run,) = tmp_path.iterdir()
    events = EventAccumulator(str(run), size_guidance={"images": 1, "scalars": 1, "tensors": 1})
    events.Reload()
    tags = {t for kind in ("scalars", "images", "tensors") for t in events.Tags()[kind]}
    tags = {t.removesuffix("/text_summary") for t in tags}
    page = (ROOT / "docs" / "rundir.md").read_text()
    missing = {t for t in tags if f"`{t}`" not in page}
    assert tags and not missing, f"tags not on docs/rundir.md: {sorted(missing)}"
