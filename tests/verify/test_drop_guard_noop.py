"""A dropped guard that changes no reachable state is said so, and k-induction is not run on it.

``verify hazards.json --level 2 --lemma energyNonNegative --drop-guard energy``
was VALID over the same 144,208 states and then spent 554 s in k-induction:
the drop happens (the model's text changes), but the hazards mission's battery
suffices for every plan, so without the guard nothing new is reachable.
"""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

from gravitas_smt.cli import main
from gravitas_smt.mission import load_mission
from gravitas_smt.mission.build import mission_model
from gravitas_smt.result import Verdict
from gravitas_smt.verify.lemmas import lemma
from gravitas_smt.verify.verifier import check_lemma

HAZARDS = EXAMPLES / "missions" / "hazards.json"


def _drop_adds_no_state(level: int) -> None:
    m = load_mission(HAZARDS)
    assert mission_model(m, level).guards != mission_model(m, level, {"energy"}).guards
    r = check_lemma(m, level, lemma("energy"), "both", drop_guards=["energy"])
    assert r.verdict is Verdict.VALID and r.method == "explicit"
    assert "induction" not in r.details and r.details["explicit"]["drop_changes_nothing"]
    assert "adds no reachable state" in r.reason


@pytest.mark.slow  # the regression as reported: Level 2, 144,208 states searched twice
def test_the_drop_happens_but_adds_no_state():
    _drop_adds_no_state(2)


def test_the_drop_happens_but_adds_no_state_at_level_1():
    """The same path (the drop, the same states, no k-induction) on the Level 1 model, in a fraction of the time."""
    _drop_adds_no_state(1)


def test_a_drop_that_matters_is_still_caught_by_both_methods():
    m = load_mission(HAZARDS)
    r = check_lemma(m, 2, lemma("obstacle"), "both", drop_guards=["clearance"])
    assert r.verdict is Verdict.NOT_VALID and r.method == "both" and r.trace


@pytest.mark.slow  # a few seconds: the fast tier keeps its cheaper twins
def test_cli_says_so(capsys):
    code = main(["verify", str(HAZARDS), "--level", "2", "--lemma", "energyNonNegative",
                 "--drop-guard", "energy"])
    out = capsys.readouterr().out
    assert code == 0 and "note: dropping energy adds no reachable state" in out
