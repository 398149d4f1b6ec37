"""Numbers in a report's notes come from the runs or the code, never from the keyboard.

A report's ``notes`` (:attr:`sbrl.report.Rendered.notes`) are built with format fields:
``f"{share:.0%} of the runs"``. Whatever a format field prints is computed when the report
is rendered; whatever the source spells out literally is not. :func:`typed_numbers` finds
the literal text of the experiment modules (string constants and the literal parts of
f-strings, never their format specs) that carries a digit and appears in the rendered
notes: a number typed by hand. Tokens that name rather than measure are allowed
(:data:`NAMING`): claim ids, figure and table ids, equations, sections, algorithms, pages,
environment versions.

Hand-written observations about particular earlier runs (pilots, a machine comparison) are
allowed only as a labelled, dated quote (:func:`hand_written`); :func:`typed_numbers` skips
such quotes, and the report shows the label. Notes about the paper runs themselves are
:class:`sbrl.report.PaperNotes`, rendered only in paper reports under a line naming the runs
they quote.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Iterable, List

#: tokens with digits that name something (a claim, a figure, an equation, a section, an
#: environment's version), not a measured or chosen number
NAMING = re.compile("|".join([
    r"C-\d+\.\d+-[a-z0-9-]+",                                   # claim ids
    r"\b(?:fig|table|Fig\.|Figure|Table|figure)[- ]?\d+\.\d+[a-z]?",  # figure and table ids
    r"\bfig_\d+_\d+\b",                                          # experiment names
    r"\b(?:eqs?\.|Eqs?\.|equations?|Equations?) ?\(?\d+\.\d+\)?(?:(?:,| and| or|–) ?\d+\.\d+)*",
    r"\((?:\d+\.\d+)\)",                                         # "(2.14)": an equation number
    r"§ ?\d+(?:\.\d+)*",                                         # sections
    r"\b(?:[Ss]ections?|[Cc]hapters?|ch\.|[Aa]lgorithm|[Tt]heorem)[- ]\d+(?:\.\d+)*(?:[–-]\d+(?:\.\d+)*)?",
    r"\b[\w./-]+\.(?:yaml|py|md|npz|csv|png|gif)\b",                # file names
    r"\b(?:19|20)\d\d\b", r"\[\d+\]",                              # citations: a year, a reference
    r"\bpp?\. \d+(?:[–-]\d+)?",                                  # pages
    r"\b[A-Z][A-Za-z]+-v\d+\b",                                  # gymnasium ids (LunarLander-v3)
    r"\b[Bb]ox2[Dd]\b", r"\b\d-D\b",                             # names: Box2D, a 2-D arm
    r"`[^`]*`",                                                  # code: a command, a config key
    r"1/\(1 − γ\)", r"1 − γ", r"1/β", r"2b \+ 1", r"\bb/10\b", r"\bt ?\+ ?1\b", r"\bv = 0\b",  # the equations' own constants
]))
#: a piece that is one identifier with digits (an arm ``n101``, a metric ``task1_steps``)
IDENTIFIER = re.compile(r"\s*[A-Za-z_][A-Za-z_.]*[0-9][A-Za-z0-9_.]*\s*")
#: a piece that is a bare number: a value the code compares or strips (``"0"``, ``"1 "``),
#: which a rendered number contains by chance; a bare number typed between two format
#: fields is the one thing this check cannot tell from a computed one
BARE_NUMBER = re.compile(r"\s*[0-9.]+\s*")
#: the label that opens a hand-written quote (:func:`hand_written`)
QUOTE_LABEL = "Hand-written"


def hand_written(text: str, about: str) -> str:
    """``text`` as a labelled blockquote: "*Hand-written, about <about> (not computed from the
    runs above):*" then the text, every line quoted. ``about`` names the runs and their date,
    e.g. "pilot runs of 2026-12-14, 21 states, seed 0"."""
    if not about.strip():
        raise ValueError("a hand-written quote names the runs it is about, with their date")
    lines = [f"> *{QUOTE_LABEL}, about {about.strip()} (not computed from the runs above):*", ">"]
    lines += [f"> {line}".rstrip() for line in text.strip().splitlines()]
    return "\n".join(lines)


def without_quotes(notes: str) -> str:
    """The notes without their hand-written quotes (blockquotes that open with the label)."""
    out, quoted = [], False
    for line in notes.splitlines():
        if line.startswith(f"> *{QUOTE_LABEL},"):
            quoted = True
        elif not line.startswith(">"):
            quoted = False
        if not quoted:
            out.append(line)
    return "\n".join(out)


def literal_pieces(path: Path) -> List[str]:
    """The literal text of a module: every string constant and every literal part of an
    f-string (the text between its format fields), but not format specs (``.2f``) and not
    docstrings."""
    tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FormattedValue) and node.format_spec is not None:
            skip.update(id(n) for n in ast.walk(node.format_spec))
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                skip.add(id(first.value))
    return [node.value for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip]


def _digit_bearing(piece: str) -> str:
    """The piece with its naming tokens blanked; "" if no digit is left, or if the piece is
    an identifier or a bare number (:data:`IDENTIFIER`, :data:`BARE_NUMBER`)."""
    if IDENTIFIER.fullmatch(piece) or BARE_NUMBER.fullmatch(piece):
        return ""
    left = NAMING.sub(" ", piece)
    return left if re.search(r"[0-9]", left) else ""


def typed_numbers(notes: str, sources: Iterable[Path]) -> List[str]:
    """The literal pieces of ``sources`` that carry a digit (beyond naming tokens) and appear
    in ``notes`` outside hand-written quotes: numbers typed into the notes by hand."""
    text = without_quotes(notes)
    found = []
    for path in sources:
        for piece in literal_pieces(path):
            if piece.strip() and _digit_bearing(piece) and piece in text:
                found.append(piece)
    return sorted(set(found), key=lambda p: (len(p), p))


def experiment_sources() -> List[Path]:
    """Every source file of ``experiments/``: a report's notes may be built by its own module,
    a shared helper (``_curves.py``) or another figure's module it imports."""
    from sbrl import REPO_ROOT

    return sorted(p for p in (REPO_ROOT / "experiments").glob("*.py") if p.name != "__init__.py")
