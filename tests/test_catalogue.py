"""CATALOGUE.md agrees with the experiment modules, the Makefile and the repo.

- every claim id of every experiment module's CLAIMS is listed in CATALOGUE.md under that
  figure's section, and a reproduced figure's section lists no id its module lacks;
- every figure with an experiment module has a section marked reproduced (with a paper
  report) or implemented (runnable, no paper report yet), and only those;
- such a section names its make target (in the Makefile's FIGURES); a reproduced one links
  its report;
- CATALOGUE.md points nowhere outside the repo.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from sbrl.report import experiment_modules

ROOT = Path(__file__).resolve().parents[1]
CATALOGUE = ROOT / "CATALOGUE.md"

SECTION = re.compile(r"^###\s+(\S+)\s+—", re.M)          # "### fig-3.1 — title"
CLAIM_ROW = re.compile(r"^\|\s*(C-[^\s|]+)\s*\|", re.M)  # "| C-3.1-rv-order | ..."
CLAIM_ID = re.compile(r"^C-[0-9]+\.[0-9]+-[a-z0-9]+(?:-[a-z0-9]+)*$")
STATUS = re.compile(r"^\*\*Status:\*\*\s*(reproduced|implemented|not yet|illustration)\b", re.M)
RUNNABLE = ("reproduced", "implemented")
TARGET = re.compile(r"`make (reproduce-[^\s`]+)`")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _sections() -> dict:
    """section id → its text (up to the next ### or ## heading)."""
    text = CATALOGUE.read_text(encoding="utf-8")
    heads = list(SECTION.finditer(text))
    out = {}
    for i, m in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(text)
        body = text[m.end():end]
        chapter = re.search(r"^##\s", body, re.M)  # a chapter heading ends the section too
        out[m.group(1)] = body[:chapter.start()] if chapter else body
    assert len(out) == len(heads), "a section id appears twice in CATALOGUE.md"
    return out


def _status(body: str) -> str:
    m = STATUS.search(body)
    assert m, "section without a **Status:** line"
    return m.group(1)


def _module_claims() -> dict:
    """figure id → its experiment module's CLAIMS, as a tuple."""
    return {figure: tuple(importlib.import_module(module).CLAIMS)
            for figure, module in experiment_modules().items()}


def _makefile_figures() -> list:
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    m = re.search(r"^FIGURES\s*\??=\s*(.*)$", text, re.M)
    assert m, "no FIGURES list in the Makefile"
    return m.group(1).split()


def test_catalogue_exists_with_sections():
    sections = _sections()
    assert sections, "CATALOGUE.md has no ### <figure> — <title> sections"
    for figure, body in sections.items():
        _status(body)  # every section states its status


def test_every_module_claim_is_catalogued_under_its_figure():
    sections = _sections()
    for figure, claims in _module_claims().items():
        assert figure in sections, f"{figure} has an experiment module but no section in CATALOGUE.md"
        listed = CLAIM_ROW.findall(sections[figure])
        missing = [c for c in claims if c not in listed]
        assert not missing, f"{figure}: module claims {missing} not listed in its CATALOGUE.md section"
        extra = [c for c in listed if c not in claims]
        assert not extra, f"{figure}: CATALOGUE.md lists {extra}, which the module's CLAIMS lacks"


def test_claim_ids_well_formed_and_unique():
    sections = _sections()
    seen = {}
    for figure, body in sections.items():
        for claim in CLAIM_ROW.findall(body):
            assert CLAIM_ID.match(claim), f"{figure}: malformed claim id {claim!r}"
            assert claim not in seen, f"{claim} listed under both {seen[claim]} and {figure}"
            seen[claim] = figure
    for figure, claims in _module_claims().items():
        assert len(set(claims)) == len(claims), f"{figure}: duplicate ids in CLAIMS"
        for claim in claims:
            assert CLAIM_ID.match(claim), f"{figure}: malformed claim id {claim!r} in CLAIMS"


def test_runnable_sections_are_exactly_the_implemented_figures():
    sections = _sections()
    runnable = {f for f, body in sections.items() if _status(body) in RUNNABLE}
    assert runnable == set(experiment_modules()), (
        f"marked reproduced/implemented without a module: {sorted(runnable - set(experiment_modules()))}; "
        f"module without a reproduced/implemented section: {sorted(set(experiment_modules()) - runnable)}")


def test_runnable_sections_name_a_make_target_and_reproduced_ones_link_their_report():
    figures = _makefile_figures()
    for figure, body in _sections().items():
        status = _status(body)
        if status not in RUNNABLE:
            continue
        targets = TARGET.findall(body)
        assert f"reproduce-{figure}" in targets, f"{figure}: no `make reproduce-{figure}` in its section"
        for target in targets:
            name = target[len("reproduce-"):]
            assert name in figures, f"{figure}: `make {target}` is not in the Makefile's FIGURES"
        report = f"reports/{figure}/README.md"
        if status == "reproduced":
            assert report in LINK.findall(body), f"{figure}: its section does not link {report}"
        else:  # implemented: no paper report yet, so no link to one
            assert not (ROOT / report).exists(), f"{figure} has a paper report: mark it reproduced and link it"


@pytest.mark.parametrize("forbidden", ["../", "/work/", "REPRODUCTION.md"])
def test_no_pointer_outside_the_repo(forbidden):
    """No relative path that leaves the repo, no absolute path of this machine, no file of
    the project's private specification: a user of the repo has none of them."""
    assert forbidden not in CATALOGUE.read_text(encoding="utf-8")


def test_links_stay_inside_the_repo_and_resolve():
    text = CATALOGUE.read_text(encoding="utf-8")
    for link in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", link):  # http:, https:, file:, mailto: ...
            pytest.fail(f"CATALOGUE.md links outside the repo: {link}")
        path = link.split("#", 1)[0]
        if not path:
            continue
        assert not Path(path).is_absolute(), f"absolute path in CATALOGUE.md: {link}"
        target = (ROOT / path).resolve()
        assert target.is_relative_to(ROOT), f"CATALOGUE.md link leaves the repo: {link}"
        assert target.exists(), f"CATALOGUE.md links a missing file: {link}"
    # paths in backticks must stay in the repo too
    for code in re.findall(r"`([^`]+)`", text):
        assert not code.startswith(("/", "..")), f"CATALOGUE.md names a path outside the repo: {code}"


def test_each_figure_lists_the_readings_its_sweep_runs():
    from sbrl.app import readings_of
    from sbrl.report import experiment_of

    sections = _sections()
    for figure in experiment_modules():
        readings = readings_of(experiment_of(figure))
        if len(readings) == 1:
            continue
        line = re.search(r"^\*\*Readings:\*\*(.*?)(?:\n\n|\Z)", sections[figure], re.M | re.S)
        assert line, f"{figure}: its sweep runs readings {readings[1:]} but its section has no **Readings:** line"
        listed = set(re.findall(r"`([a-z0-9_]+)`", line.group(1)))
        assert listed == set(readings), f"{figure}: CATALOGUE lists {sorted(listed)}, the sweep runs {readings}"
