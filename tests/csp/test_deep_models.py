"""Deep but finite models: nesting depth is bounded by memory, not by Python's stack.

A chain of prefixes, a chain of sequenced ``a -> Skip`` and nested ``if``s are each
finite and deadlock-free. The process terms are hashed, compared, stepped and
printed with explicit stacks (csp/ast.py, csp/semantics.py), ``;`` chains are
nested to the right (csp/transform.py ``seq_chain``) so exploring one is linear,
and the parse itself (LALR, lark's ``Transformer_NonRecursive``) keeps no Python
frame per level. As text, the parser's nesting limit (3,000) bounds the depth.
"""

from __future__ import annotations

import pytest

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.ast import (
    Assertion,
    AssertKind,
    EventRef,
    IfProc,
    Model,
    Prefix,
    ProcCall,
    ProcDef,
    Seq,
    Skip,
)
from gravitas_smt.csp.parser import parse_items
from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.lang.ast import Binary, Const, Name
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.result import Verdict


def chain_text(n: int) -> str:
    return "P() = " + " -> ".join(["a"] * n) + " -> Skip;\n#assert P() deadlockfree;\n"


def seq_text(n: int) -> str:
    return "P() = " + "; ".join(["a -> Skip"] * n) + ";\n#assert P() deadlockfree;\n"


def if_text(n: int) -> str:
    body = "Skip"
    for i in range(n):
        body = f"if (x == {i % 3}) {{ {body} }} else {{ a -> Skip }}"
    return "var x = 0;\nP() = " + body + ";\n#assert P() deadlockfree;\n"


TEXTS = {"prefixes": chain_text, "sequence": seq_text, "ifs": if_text}


def chain_ast(n: int):
    body = Skip()
    for _ in range(n):
        body = Prefix(EventRef("a"), body)
    return body


def seq_ast(n: int):
    a = Prefix(EventRef("a"), Skip())
    body = a
    for _ in range(n - 1):
        body = Seq(a, body)
    return body


def if_ast(n: int):
    body = Skip()
    for i in range(n):
        body = IfProc(Binary("==", Name("x"), Const(i % 3)), body, Prefix(EventRef("a"), Skip()))
    return body


ASTS = {"prefixes": chain_ast, "sequence": seq_ast, "ifs": if_ast}
# states of the deadlock check: the chains visit every position and the end; the ifs take the
# first test (x == 0, false at every third level only), so the path is short
STATES = {"prefixes": lambda n: n + 2, "sequence": lambda n: n + 2}


def deadlockfree(model: Model):
    return check_assertion(model, model.assertions[0])


@pytest.mark.parametrize("kind", sorted(TEXTS))
def test_deep_model_as_text_at_2000_levels_is_deadlock_free(kind):
    r = deadlockfree(parse_model(TEXTS[kind](2000)))
    assert r.verdict is Verdict.VALID
    if kind in STATES:
        assert r.stats.states == STATES[kind](2000)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(ASTS))
def test_deep_model_at_20000_levels_is_deadlock_free(kind):
    x = VarDecl("x", (0,))
    model = Model(
        (x,),
        {},
        {},
        {"P": ProcDef("P", (), ASTS[kind](20_000))},
        (Assertion(ProcCall("P"), AssertKind.DEADLOCKFREE, "P() deadlockfree"),),
    )
    r = deadlockfree(model)
    assert r.verdict is Verdict.VALID
    if kind in STATES:
        assert r.stats.states == STATES[kind](20_000)


# the deepest text the parser's nesting limit admits (csp.parser.MAX_NESTING, 3,000: an if
# level of if_text counts one, and its innermost else branch one more); 20,000 levels as text
# are refused before parsing (tests/csp/test_parse_limits.py), as an AST they are fine (above)
DEEPEST_TEXT = 2_999


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(TEXTS))
def test_deep_model_text_at_the_nesting_limit_parses(kind):
    """The syntax half (LALR parse and transformer) at the deepest nesting the parser admits."""
    items = parse_items(TEXTS[kind](DEEPEST_TEXT))
    assert items is not None


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(TEXTS))
def test_deep_model_text_at_the_nesting_limit_resolves_and_is_deadlock_free(kind):
    """The whole front end and the search at the nesting limit, under Python's default recursion limit."""
    r = deadlockfree(parse_model(TEXTS[kind](DEEPEST_TEXT)))
    assert r.verdict is Verdict.VALID
    if kind in STATES:
        assert r.stats.states == STATES[kind](DEEPEST_TEXT)


# a ;-chain nested to the right explores as PAT's left-nested reading, Skips between elements included
CHAINS = [
    ["a -> Skip", "b -> Skip", "c -> Skip"],
    ["a -> Skip", "Skip", "b -> Skip"],
    ["Skip", "Skip", "a -> Skip"],
    ["a -> Skip", "Skip", "Skip", "b -> c -> Skip", "Skip"],
    ["(a -> Skip [] b -> Skip)", "Skip", "tau -> Skip", "Q()", "c -> Skip"],
    ["Q()", "Skip", "Q()"],
]


def left_nested(parts: list[str]) -> str:
    out = parts[0]
    for q in parts[1:]:
        out = f"({out}; {q})"
    return out


def graph(text: str):
    model = parse_model(text)
    r = check_assertion(model, model.assertions[0])
    return r.verdict, r.stats.states, r.stats.transitions, r.witness


@pytest.mark.parametrize("parts", CHAINS, ids=lambda p: "; ".join(p))
@pytest.mark.parametrize("loop", [False, True])
def test_right_nested_chain_explores_as_the_left_nested_reading(parts, loop):
    tail = "; P()" if loop else ""
    decls = "Q() = q -> Skip;\n"
    for kind in ("deadlockfree", "nonterminating"):
        chain = f"{decls}P() = {'; '.join(parts)}{tail};\n#assert P() {kind};"
        left = f"{decls}P() = {left_nested(parts)}{tail};\n#assert P() {kind};"
        assert graph(chain) == graph(left)
