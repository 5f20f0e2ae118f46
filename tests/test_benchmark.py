"""scripts/benchmark.py's tables for the documentation: what it writes, and its refusal of an
output folder that does not exist (no timing is asserted: the numbers depend on the machine)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "benchmark.py"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300
    )


def test_pi2_section_measures_both_floors_and_the_whole_file_keeps_the_other_sections(
    tmp_path: Path,
) -> None:
    out = tmp_path / "benchmark.md"
    earlier = "<!-- written by an earlier run -->\n\n**inverse kinematics, measured before**\n"
    (tmp_path / "benchmark_ik.md").write_text(earlier)
    done = run("--out", str(out), "--only-out", "--sections", "pi2", "--repeat", "2")
    assert done.returncode == 0, done.stderr
    section = (tmp_path / "benchmark_pi2.md").read_text()
    rows = [line for line in section.splitlines() if line.startswith("| ") and "×" in line]
    assert [row.split("|")[1].strip() for row in rows] == ["1", "10", "50"]
    for row in rows:
        cells = [cell.strip() for cell in row.split("|")[1:-1]]
        update, two, two_ratio, one, one_ratio = (float(c.rstrip("×")) for c in cells[1:6])
        # each ratio is the update over its floor (rounded as printed)
        assert abs(update / two - two_ratio) <= 0.05 * two_ratio + 0.05
        assert abs(update / one - one_ratio) <= 0.05 * one_ratio + 0.05
        update_calls, floor_calls = (int(c) for c in cells[6].split(","))
        assert floor_calls < update_calls
    whole = out.read_text()
    assert section.split("\n", 2)[2] in whole  # the section as written
    assert "**inverse kinematics, measured before**" in whole  # an earlier section is kept
    assert whole.index("PI² update") < whole.index("inverse kinematics, measured before")


def test_an_output_folder_that_does_not_exist_is_refused_before_measuring(tmp_path: Path) -> None:
    done = run("--out", str(tmp_path / "missing" / "benchmark.md"), "--only-out")
    assert done.returncode == 2
    assert (
        done.stderr.strip()
        .splitlines()[-1]
        .endswith(f"folder {tmp_path / 'missing'} does not exist")
    )
    assert "torch" not in done.stdout  # nothing measured
    assert not (tmp_path / "missing").exists()
