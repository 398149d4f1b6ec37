"""sbrl.report.notes: a number typed into a report's notes is found; one a format field
prints, a naming token (claim id, figure, equation, section), a format spec and a labelled
hand-written quote are not. (Every experiment's notes are checked at smoke scale in
tests/test_harness.py.)"""

from __future__ import annotations

import textwrap

import pytest

from sbrl.report.notes import hand_written, literal_pieces, typed_numbers, without_quotes

SOURCE = textwrap.dedent('''
    """A docstring with 10 seeds is not notes."""
    WINDOW = 10

    def notes(share, n, runs):
        rows = [f"{share:.0%} of the runs reach the goal in the last {WINDOW} episodes.",
                f"The dissertation's agents keep 11.5 RVs on average (Table 4.1); ours {n:.1f}.",
                "C-4.3-rvm-fewest-steps is decided by eq. 2.14's β, §3.1 and fig-4.3's runs.",
                f"Over {runs} runs of 200 minibatches each."]
        return "\\n".join(rows)
''')


@pytest.fixture
def module(tmp_path):
    path = tmp_path / "fig_x.py"
    path.write_text(SOURCE)
    namespace = {}
    exec(compile(SOURCE, str(path), "exec"), namespace)
    return path, namespace["notes"]


def test_typed_numbers_are_found_and_computed_ones_are_not(module):
    path, notes = module
    text = notes(0.42, 88.0, 30)
    found = typed_numbers(text, [path])
    assert found == [" runs of 200 minibatches each.",
                     "The dissertation's agents keep 11.5 RVs on average (Table 4.1); ours "]
    # the computed fields (42%, 10 from WINDOW, 88.0, 30) and the naming tokens pass
    assert not any("reach the goal" in f or "decided by" in f for f in found)


def test_format_specs_and_docstrings_are_not_literal_text(module):
    path, _ = module
    pieces = literal_pieces(path)
    assert ".0%" not in pieces and ".1f" not in pieces
    assert not any("docstring" in p for p in pieces)
    assert " runs of 200 minibatches each." in pieces


def test_a_hand_written_quote_is_labelled_dated_and_skipped(module):
    path, notes = module
    quote = hand_written("Pilot: 11.5 RVs on average (Table 4.1); ours ", "the pilot runs of 2026-12-12")
    assert quote.splitlines()[0] == ("> *Hand-written, about the pilot runs of 2026-12-12 (not computed from the "
                                     "runs above):*")
    text = "Computed: 42%.\n\n" + quote + "\n\nAfter the quote."
    assert "Pilot" not in without_quotes(text) and "After the quote." in without_quotes(text)
    assert typed_numbers(text, [path]) == []
    with pytest.raises(ValueError):
        hand_written("x", " ")
