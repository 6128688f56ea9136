"""The bundled missions' GTNs: the direct semantics and the CSP# pipeline agree on the optimum."""

from __future__ import annotations

import pytest

from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.gtn import gtn_system, optimum
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.mission.spec import load_mission
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from tests.conftest import EXAMPLES

#: Level 2 of tiny and case-study (1-2 s each) run in the slow tier; two-areas-tight keeps Level 2 fast
CASES = [pytest.param(name, level, marks=[pytest.mark.slow] if level == 2 and name != "two-areas-tight" else [])
         for name in ("tiny", "two-areas-tight", "case-study") for level in (1, 2)]


def _agree(name: str, level: int) -> None:
    g = load_mission(EXAMPLES / "missions" / f"{name}.json").gtn(level)
    model, names = gtn_model_and_names(g)
    result = check_assertion(model, model.assertions[0])
    direct = optimum(g)
    assert result.verdict is Verdict.VALID and direct is not None
    assert result.value == direct.value
    labels = {g.task(t).label: names.event[t] for t in g.tasks}
    assert replay(gtn_system(g), [labels[e] for e in direct.trace], implicit_tau=True).ok


@pytest.mark.parametrize("name, level", CASES)
def test_direct_semantics_and_explicit_engine_agree(name, level):
    _agree(name, level)


@pytest.mark.slow
def test_hazards_level_2():
    _agree("hazards", 2)
