"""MkDocs hooks of the torchpi2 site: generated pages and files, never typed by hand.

- ``<!-- flags -->`` in a page becomes the flag reference, built from ``train.py``'s parser
  (which is built from :class:`torchpi2.jobs.TrainConfig` and the options that tasks and learners
  declare, :mod:`torchpi2.options`), so the reference cannot drift from ``--help``.
- The figures under ``experiments/results/`` are served at the same path in the site, so the
  pages show the files the experiment scripts wrote; the results tables that no page includes
  (``--8<--``), such as every setting the protocol tried, become pages of their own there.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ("*.png", "*.gif")


def flag_table() -> str:
    """The Markdown table of every ``train.py`` flag: name and value, help, default."""
    from torchpi2.cli import parser

    rows = ["| flag | meaning | default |", "|---|---|---|"]
    for action in parser()._actions:
        if not action.option_strings or action.dest == "help":
            continue
        names = ", ".join(f"`{name}`" for name in action.option_strings)
        if action.choices:
            names += f" `{{{','.join(action.choices)}}}`"
        elif action.nargs != 0 and not isinstance(action, argparse.BooleanOptionalAction):
            names += f" `{action.metavar or action.dest.upper()}`"
        text = (action.help or "").replace("%%", "%").replace("|", "\\|")
        default = "" if action.default in (None, False) else f"`{action.default}`"
        if isinstance(action, argparse._StoreFalseAction):
            default = ""
        rows.append(f"| {names} | {text} | {default} |")
    return "\n".join(rows)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if "<!-- flags -->" in markdown:
        markdown = markdown.replace("<!-- flags -->", flag_table())
    return markdown


def included() -> set[str]:
    """The files that a page of the site includes with ``--8<-- "PATH"``."""
    pattern = re.compile(r'^--8<-- "([^"]+)"', re.M)
    return {
        name for page in (ROOT / "docs").rglob("*.md") for name in pattern.findall(page.read_text())
    }


def on_files(files, config):
    results = ROOT / "experiments" / "results"
    skip = included()
    for pattern in (*FIGURES, "*.md"):
        for path in sorted(results.rglob(pattern)):
            uri = path.relative_to(ROOT).as_posix()
            if "tb" in path.relative_to(results).parts or uri in skip:
                continue
            files.append(
                File(
                    uri,
                    src_dir=str(ROOT),
                    dest_dir=config["site_dir"],
                    use_directory_urls=config["use_directory_urls"],
                )
            )
    return files
