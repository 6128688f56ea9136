"""The bundled GTN example (examples/gtn/auv_survey.py) against a brute-force oracle."""

from __future__ import annotations

import importlib.util
import math
from itertools import permutations

import pytest

from tests.conftest import EXAMPLES


def _example():
    spec = importlib.util.spec_from_file_location("auv_survey", EXAMPLES / "gtn" / "auv_survey.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


EX = _example()


def oracle(energy: int, r: float, e: float) -> int | None:
    """Best Λ over every order of every non-empty set of areas, then home (goto(0): pos != 0)."""
    cost = lambda x: math.floor(r * float(x) ** e)  # noqa: E731
    best = None
    for k in (1, 2, 3):
        for order in permutations((1, 2, 3), k):
            left, lam, pos = energy, 0, 0
            for i in order:
                for used in (EX.DIST[pos][i], EX.SURVEY[i]):
                    if left < used:
                        break
                    left, lam = left - used, lam - cost(used)
                else:
                    lam, pos = lam + EX.REWARD[i], i
                    continue
                break
            else:
                if left >= EX.DIST[pos][0]:
                    lam += EX.RENDEZVOUS - cost(EX.DIST[pos][0])
                    best = lam if best is None else max(best, lam)
    return best


def test_hand_worked_case():
    # home -> 2 -> 3 -> home: energy 10+15+4+12+8 = 49 <= 50; 50 + 40 + 100 - 49 = 141
    value, tasks, direct = EX.plan(EX.auv_gtn())
    assert value == direct == oracle(EX.ENERGY, 1.0, 1.0) == 141
    assert [t for t in tasks if t.startswith("survey")] in (
        ["survey(2)", "survey(3)"],
        ["survey(3)", "survey(2)"],
    )


@pytest.mark.parametrize(
    "energy, r, e", [(30, 1.0, 1.0), (45, 0.5, 1.5), (70, 2.0, 0.5), (15, 1.0, 1.0), (5, 1.0, 1.0)]
)
def test_against_the_oracle(energy, r, e):
    value, _, direct = EX.plan(EX.auv_gtn(energy, r, e))
    assert value == direct == oracle(energy, r, e)


def test_main_prints_and_agrees(capsys):
    assert EX.main([]) == 0
    assert "Lambda = 141" in capsys.readouterr().out


def test_bundled_csp_is_the_emitted_text_and_checks_on_its_own():
    from gravitas_smt.csp import load_model
    from gravitas_smt.explicit.check import check_assertion
    from gravitas_smt.gtn import to_csp

    path = EXAMPLES / "gtn" / "auv_survey.csp"
    hint = "regenerate: python examples/gtn/auv_survey.py --csp > examples/gtn/auv_survey.csp"
    assert path.read_text() == to_csp(EX.auv_gtn()), hint
    model = load_model(path)  # the plain CSP# route: tables are never-written arrays here
    assert check_assertion(model, model.assertions[0]).value == 141
