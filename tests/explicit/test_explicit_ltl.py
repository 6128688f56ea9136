"""LTL: the Büchi translation and the product search, against a direct lasso semantics.

On random small systems and random formulas: a reported counterexample (prefix + loop) is
replayed and must violate the formula under the textbook semantics of LTL on a lasso; a VALID
answer must survive every lasso up to a length bound.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.ast import LBinary, LProp, LUnary
from gravitas_smt.explicit.ltl import TRUE_F, nnf, to_buchi
from gravitas_smt.lang.ast import Name
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from tests._twins import slow_twin

PROPS = ("p", "q")


def formulas():
    leaf = st.sampled_from([LProp(Name(x)) for x in PROPS])
    return st.recursive(
        leaf,
        lambda f: st.one_of(
            st.builds(lambda a: LUnary("!", a), f),
            st.builds(lambda a: LUnary("[]", a), f),
            st.builds(lambda a: LUnary("<>", a), f),
            st.builds(lambda a: LUnary("X", a), f),
            st.builds(LBinary, st.sampled_from(["&&", "||", "->", "U", "R"]), f, f),
        ),
        max_leaves=4,
    )


def text_of(f) -> str:
    if isinstance(f, LProp):
        return f.expr.name
    if isinstance(f, LUnary):
        return f"{f.op} ({text_of(f.arg)})"
    return f"({text_of(f.left)}) {f.op} ({text_of(f.right)})"


def holds(f, labels: list[set], loop: int, i: int = 0) -> bool:
    """``f`` at position i of the lasso ``labels[0..n-1]`` whose last position goes back to ``loop``."""
    n = len(labels)
    nxt = [k + 1 for k in range(n - 1)] + [loop]

    def sat(g) -> list[bool]:
        if isinstance(g, LProp):
            return [g.expr.name in labels[k] for k in range(n)]
        if isinstance(g, LUnary):
            a = sat(g.arg)
            if g.op == "!":
                return [not x for x in a]
            if g.op == "X":
                return [a[nxt[k]] for k in range(n)]
            g = LBinary("U", LProp(Name("true")), g.arg) if g.op == "<>" else LUnary("!", LBinary("U", LProp(Name("true")), LUnary("!", g.arg)))
            return sat(g)
        a, b = sat(g.left), sat(g.right)
        if g.op == "&&":
            return [x and y for x, y in zip(a, b, strict=True)]
        if g.op == "||":
            return [x or y for x, y in zip(a, b, strict=True)]
        if g.op == "->":
            return [(not x) or y for x, y in zip(a, b, strict=True)]
        if g.op == "R":
            return sat(LUnary("!", LBinary("U", LUnary("!", g.left), LUnary("!", g.right))))
        # U: least fixed point
        val = list(b)
        for _ in range(n + 1):
            val = [b[k] or (a[k] and val[nxt[k]]) for k in range(n)]
        return val

    labels = [set(s) | {"true"} for s in labels]
    return sat(f)[i]


@st.composite
def systems(draw):
    n = draw(st.integers(1, 4))
    succ = {a: draw(st.lists(st.integers(0, n - 1), min_size=0, max_size=2, unique=True)) for a in range(n)}
    label = {a: draw(st.sets(st.sampled_from(PROPS))) for a in range(n)}
    return n, succ, label


def model_text(n, succ, label, formula) -> str:
    lines = [f"var s:{{0..{n - 1}}} = 0;"]
    for x in PROPS:
        states = [a for a in range(n) if x in label[a]]
        cond = " || ".join(f"s == {a}" for a in states) or "false"
        lines.append(f"#define {x} ({cond});")
    branches = [f"[s == {a}] go.{a}.{b}{{s = {b};}} -> P()" for a in range(n) for b in succ[a]]
    lines.append("P() = " + (" [] ".join(branches) or "Stop") + ";")
    lines.append(f"#assert P() |= {text_of(formula)};")
    return "\n".join(lines)


def lassos(n, succ, bound):
    """Every run prefix of length <= bound closed into a lasso (dead ends stutter)."""
    todo = [[0]]
    while todo:
        path = todo.pop()
        last = path[-1]
        if not succ[last]:
            yield path, len(path) - 1
            continue
        for j, x in enumerate(path):
            if x in succ[last]:
                yield path, j
        if len(path) < bound:
            todo += [[*path, b] for b in succ[last]]


@settings(max_examples=60, deadline=None)
@given(systems(), formulas())
def test_ltl_answers_agree_with_lasso_semantics(sys_, formula):
    n, succ, label = sys_
    model = parse_model(model_text(n, succ, label, formula))
    r = check(model, 0)
    if r.verdict is Verdict.NOT_VALID:
        from gravitas_smt.csp.compile import build_system

        system = build_system(model, model.assertions[0].process)
        loop = r.loop or ()
        states = [0] + [int(e.split(".")[2]) for e in (*r.witness, *loop)]
        assert replay(system, [*r.witness, *loop]).ok
        if r.loop is None:  # `[] p` answered as an invariant: the last state violates p
            assert isinstance(formula, LUnary) and formula.op == "[]"
            assert not holds(formula.arg, [label[states[-1]]], 0)
        else:
            if r.loop:
                run, loop_at = states[:-1], len(r.witness)
            else:  # a dead end: it stutters
                run, loop_at = states, len(states) - 1
            assert not holds(formula, [label[x] for x in run], loop_at), "the counterexample satisfies it"
    else:
        assert r.verdict is Verdict.VALID
        for path, j in lassos(n, succ, 7):
            assert holds(formula, [label[x] for x in path], j), f"lasso {path} back to {j} violates it"


test_ltl_answers_agree_with_lasso_semantics_many = slow_twin(
    test_ltl_answers_agree_with_lasso_semantics, max_examples=150
)


def test_buchi_of_always_eventually():
    atoms: list = []
    f = nnf(LUnary("[]", LUnary("<>", LProp(Name("p")))), atoms, negate=True)  # <> [] !p
    assert f == ("U", TRUE_F, ("R", ("false",), ("ap", 0, False)))
    b = to_buchi(f)
    assert b.initial and len(b.accepting) == 1


def test_event_propositions_and_counterexample_shape():
    text = "P() = a -> b -> P() [] c -> Stop;\n#assert P() |= [] <> b;\n#assert P() |= [] (a -> X b);\n#assert P() |= <> c;"
    model = parse_model(text)
    r = check(model, 0)
    assert r.verdict is Verdict.NOT_VALID and r.witness == ("c",) and r.loop == ()
    assert check(model, 1).verdict is Verdict.VALID
    r = check(model, 2)
    assert r.verdict is Verdict.NOT_VALID and r.witness == () and r.loop == ("a", "b")


def test_negation_normal_form_of_a_deeply_nested_formula_needs_no_recursion():
    """5,000 nested ``[]`` under a negation: the translation keeps its own stack."""
    from gravitas_smt.csp.ast import LProp, LUnary
    from gravitas_smt.explicit.ltl import nnf
    from gravitas_smt.lang.ast import Name

    f = LProp(Name("p"))
    for _ in range(5000):
        f = LUnary("[]", f)
    g = nnf(LUnary("!", f), [])
    depth = 0
    while g[0] == "U":  # ! [] ... [] p  is  <> ... <> !p
        assert g[1] == ("true",)
        g, depth = g[2], depth + 1
    assert depth == 5000 and g == ("ap", 0, False)
