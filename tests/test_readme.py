"""README.md is what a newcomer reads first: short, the two commands at the top, a figure
table with one time per figure, a library example that runs, and links that resolve.

- the first code block is exactly ``make reproduce-fig-4.3`` and ``make test``, each with its
  time, within the first 30 lines; the README is at most 150 lines;
- the figure table lists every experiment's figure once, in the dissertation's order
  (CATALOGUE.md's), each with one runtime;
- every ```python block of the README runs as a script (in a fresh process, from an empty
  directory) and prints what it says;
- every relative link of README.md and docs/*.md points at a file of the repository.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from sbrl.report import experiment_modules
from sbrl.report.overview import dissertation_order

README = REPO / "README.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)
LINK = re.compile(r"\]\(([^)\s]+)\)")
TIME = re.compile(r"^\d+(\.\d+)? (s|min|h)( ¹)?$")


def blocks(language: str):
    return [body for lang, body in FENCE.findall(README.read_text(encoding="utf-8")) if lang == language]


def test_the_two_commands_come_first_with_their_times():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 150
    first = FENCE.search(text)
    assert text[:first.start()].count("\n") < 30 - 3
    commands = [line.split("#")[0].strip() for line in first.group(2).splitlines()]
    assert commands == ["make reproduce-fig-4.3", "make test"]
    for line in first.group(2).splitlines():
        assert re.search(r"# (about )?\d+ min", line), line
    assert "PROFILE=smoke" in text[:text.index("## ")]  # the quick version before the first section


def test_the_figure_table_has_every_figure_once_with_one_time():
    text = README.read_text(encoding="utf-8")
    table = text.split("## The figures")[1].split("\n## ")[0]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in table.splitlines()
            if line.startswith("| ") and not line.startswith("| figure")]
    figures = [r[0] for r in rows]
    assert sorted(figures) == sorted(experiment_modules())
    order = dissertation_order()
    assert figures == sorted(figures, key=order.index)
    for figure, _, time, report in rows:
        assert TIME.match(time), f"{figure}: one runtime, e.g. '24 min' (got {time!r})"
        assert f"(reports/{figure}/README.md)" in report


def test_the_glossary_and_the_studies_section():
    text = README.read_text(encoding="utf-8")
    glossary = text.split("## Glossary")[1].split("\n## ")[0]
    for term in ("arm", "reading", "profile", "study", "claim id", "oRVM / boRVM / moRVM", "snapshot memory",
                 "stratified bootstrap"):
        assert f"- **{term}**" in glossary, term
    studies = text.split("\n## Studies\n")[1].split("\n## ")[0].strip()
    assert studies and "TODO" not in studies and "TBD" not in studies


@pytest.mark.parametrize("index", range(len(blocks("python"))))
def test_the_readmes_python_runs(index, tmp_path):
    script = tmp_path / "example.py"
    script.write_text(blocks("python")[index])
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stdout
    n_rv, n = re.search(r"^(\d+) relevance vectors of (\d+) samples$", out, re.M).groups()
    assert 0 < int(n_rv) < int(n)  # sparse
    rms = float(re.search(r"^online RMS error ([0-9.]+)$", out, re.M).group(1))
    assert rms < 0.3  # the sinc's amplitude is 1, its noise 0.1
    scores = [float(v) for v in re.search(r"^5-fold R\^2 \[([^\]]+)\]$", out, re.M).group(1).split()]
    assert len(scores) == 5 and min(scores) > 0.5


@pytest.mark.parametrize("page", ["README.md", *sorted(p.relative_to(REPO).as_posix()
                                                       for p in (REPO / "docs").glob("*.md"))])
def test_every_relative_link_resolves(page):
    path = REPO / page
    for target in LINK.findall(path.read_text(encoding="utf-8")):
        if target.startswith(("http://", "https://", "#")):
            continue
        file = target.split("#")[0]
        assert (path.parent / file).exists(), f"{page}: {target}"
