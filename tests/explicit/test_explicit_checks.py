"""Each explicit check on small models with hand-known answers, and their limits."""

from __future__ import annotations

import pytest

from gravitas_smt.api import check
from gravitas_smt.csp import parse_model
from gravitas_smt.errors import OptionError
from gravitas_smt.result import Verdict

V, NV, INC = Verdict.VALID, Verdict.NOT_VALID, Verdict.INCONCLUSIVE


def answer(text: str, index: int = 0, **options):
    return check(parse_model(text), index, **options)


def test_divergence():
    r = answer("P() = a -> Q();\nQ() = tau -> Q();\n#assert P() divergencefree;")
    assert (r.verdict, r.witness, r.loop) == (NV, ("a",), ("tau",))
    r = answer("P() = (a -> b -> P()) \\ {a, b};\n#assert P() divergencefree;")
    assert r.verdict is NV and r.loop == ("tau", "tau")
    assert answer("P() = a -> tau -> P();\n#assert P() divergencefree;").verdict is V


def test_determinism():
    r = answer("P() = a -> b -> Stop [] a -> c -> Stop;\n#assert P() deterministic;")
    assert r.verdict is NV and r.witness[0] == "a" and r.witness[1] in ("b", "c")
    assert answer("P() = a -> (b -> Stop [] c -> Stop);\n#assert P() deterministic;").verdict is V
    r = answer("P() = b -> Stop <> c -> Stop;\n#assert P() deterministic;")
    assert r.verdict is NV and len(r.witness) == 1
    # the same event to the same state twice is still deterministic
    assert answer("P() = a -> P() [] a -> P();\n#assert P() deterministic;").verdict is V


def test_nonterminating():
    r = answer("P() = a -> Skip;\n#assert P() nonterminating;")
    assert (r.verdict, r.witness) == (NV, ("a", "terminate"))
    assert answer("P() = a -> P();\n#assert P() nonterminating;").verdict is V
    r = answer("P() = a -> Stop;\n#assert P() nonterminating;")
    assert (r.verdict, r.witness) == (NV, ("a",))


def test_deadlock_ignores_termination():
    assert answer("P() = a -> Skip ||| b -> Skip;\n#assert P() deadlockfree;").verdict is V
    r = answer("P() = (a -> Skip) || (b -> a -> Skip);\n#assert P() deadlockfree;")
    assert r.verdict is V
    r = answer("P() = (a -> b -> Skip) || (b -> a -> Skip);\n#assert P() deadlockfree;")
    assert (r.verdict, r.witness) == (NV, ())


def test_reaches_with_max_min_by_hand():
    text = """var x:{0..6} = 0; var score = 0;
P() = [x < 6] inc{x = x + 1; score = score + 3;} -> P()
   [] [x < 5] jump{x = x + 2; score = score + 1;} -> P();
#define end (x == 6);
#assert P() reaches end with max(score);
#assert P() reaches end with min(score);"""
    # six incs score 18; three jumps score 3
    r = answer(text, 0)
    assert (r.verdict, r.value, r.witness) == (V, 18, ("inc",) * 6)
    r = answer(text, 1)
    assert (r.verdict, r.value, r.witness) == (V, 3, ("jump",) * 3)


def test_unreachable_goal_is_not_valid_with_every_search():
    text = "var x = 0; P() = a{x = 1;} -> P();\n#define g (x == 2);\n#assert P() reaches g;\n#assert P() reaches g with max(x);"
    for search in ("bfs", "dfs"):
        assert answer(text, 0, search=search).verdict is NV
    assert answer(text, 1).verdict is NV


LIMITED = [
    "#assert P() deadlockfree;",
    "#assert P() nonterminating;",
    "#assert P() divergencefree;",
    "#assert P() deterministic;",
    "#assert P() reaches never;",
    "#assert P() reaches never with max(x);",
    "#assert P() |= [] <> a;",
    "#assert P() |= [] nonneg;",
]


@pytest.mark.parametrize("assertion", LIMITED)
def test_limits_are_inconclusive_never_a_guess(assertion):
    text = f"var x = 0; P() = a{{x = x + 1;}} -> P();\n#define never (x < 0);\n#define nonneg (x >= 0);\n{assertion}"
    r = answer(text, max_states=50)
    assert r.verdict is INC and "state limit 50" in r.reason
    assert r.stats.states is not None and r.stats.states > 0
    r = answer(text, timeout=1e-9)  # a limit must be positive (api.check refuses 0, as plan and the CLI do)
    assert r.verdict is INC and "timeout" in r.reason


def test_unknown_search_and_refinement():
    model = parse_model("P() = a -> P();\n#assert P() deadlockfree;\n#assert P() refines P();")
    with pytest.raises(OptionError):
        check(model, 0, search="astar")
    from gravitas_smt.errors import UnsupportedError

    with pytest.raises(UnsupportedError, match="refine"):
        check(model, 1)
