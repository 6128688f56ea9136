"""The parse-time cases of issue 15: each is answered with a position, exit 2 through the CLI.

A broken 10,000-cell maze, 50,000 nested parentheses, a 100,000-term sum and
20,000 nested levels once took 10 to 60 s before their answer. A broken number
list is now read in a few tokens (the grammar's ``INT_RUN``), and the pre-scan
(``csp.parser.scan`` and ``mark_definition_ends``) refuses a text past
``MAX_TOKENS`` tokens or ``MAX_NESTING`` levels before lark runs. Their times are
``experiments/bench_parse.py``'s to print, not these tests'.
"""

from __future__ import annotations

import re

import pytest
from conftest import CORPUS

from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model, parser
from gravitas_smt.errors import ParseError

MAZE = CORPUS / "GamerNato+2022-3806ICT-Group-Assignment" / "mazes" / "100x100_0.csp"

DEEP = "nested more than 3,000 levels deep"
LARGE = "model too large: more than 100,000 tokens"


def where(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column of ``offset`` in ``text``."""
    return text.count("\n", 0, offset) + 1, offset - (text.rfind("\n", 0, offset) + 1) + 1


def refused(text: str, tmp_path, capsys) -> tuple[ParseError, str]:
    """The ParseError of ``parse_model``, and the CLI's stderr after its exit 2 on the same file."""
    with pytest.raises(ParseError) as err:
        parse_model(text, "case.csp")
    f = tmp_path / "case.csp"
    f.write_text(text)
    assert main(["parse", str(f)]) == 2
    out = capsys.readouterr().err
    assert out.startswith(f"error: {f}:{err.value.span.line}:{err.value.span.column}: ") and "Traceback" not in out
    assert out.rstrip().endswith("^")  # the line, and a caret under the column
    return err.value, out


def at(err: ParseError) -> tuple[int, int]:
    return err.span.line, err.span.column


# ------------------------------------------------------------- the broken maze


def maze_without(pattern: str, nth: int = -1) -> tuple[str, int]:
    """The maze with the ``nth`` match of ``pattern``'s group 1 deleted, and that offset."""
    text = MAZE.read_text()
    m = list(re.finditer(pattern, text))[nth]
    return text[: m.start(1)] + text[m.end(1) :], m.start(1)


def test_the_maze_parses_with_its_10000_cells(corpus_dir):
    (maze,) = [v for v in parse_model(MAZE.read_text(), str(MAZE)).variables if v.name == "maze"]
    assert maze.shape == (100, 100) and len(maze.init) == 10_000


@pytest.mark.parametrize("nth", [5, 4_000, 9_800])  # early, middle, late in the 10,000 cells
def test_the_maze_with_one_cell_deleted_is_refused_at_the_doubled_comma(nth, tmp_path, capsys, corpus_dir):
    text, gap = maze_without(r",(\d)(?=,)", nth)  # "0,1,0" -> "0,,0": the second comma is unexpected
    err, out = refused(text, tmp_path, capsys)
    assert at(err) == where(text, gap)
    assert "syntax error: unexpected ','; expected an expression" in err.message


def test_the_maze_without_the_end_of_its_table_is_refused_at_the_semicolon(tmp_path, capsys, corpus_dir):
    text, gap = maze_without(r"1,1\s*(\])\s*;", 0)
    err, _ = refused(text, tmp_path, capsys)
    assert at(err) == where(text, text.index(";", gap))
    assert "unexpected ';'; expected" in err.message and "']'" in err.message


def test_a_number_list_with_other_items_reads_as_before():
    # INT_RUN takes the plain numbers before a comma; what follows them is read item by item
    text = "#define N 2;\nvar a = [1, 2, 3 + 4, -5, -6, N, 7, 8, 0(2), 1..3, 9, 10];\nP() = a -> P();\n"
    assert parse_model(text).variables[0].init == (1, 2, 7, -5, -6, 2, 7, 8, 0, 0, 1, 2, 3, 9, 10)
    nested = parse_model("var b[2][3] = [[1, 2, 3], [4, 5, 6 * 1]];\nP() = a -> P();\n").variables[0]
    assert nested.init == (1, 2, 3, 4, 5, 6)


# --------------------------------------------------------- the size limits


def test_50000_nested_parentheses_are_refused_at_the_one_past_the_limit(tmp_path, capsys):
    head = "var x = "
    err, out = refused(head + "(" * 50_000 + "1" + ")" * 50_000 + ";\n", tmp_path, capsys)
    assert at(err) == (1, len(head) + 3_001) and DEEP in err.message
    assert "..." in out  # the 100,000-character line is shown around the caret only
    err, _ = refused("P() = " + "(" * 50_000 + "Skip" + ")" * 50_000 + ";\n", tmp_path, capsys)
    assert at(err) == (1, len("P() = ") + 3_001) and DEEP in err.message


def test_a_100000_term_sum_is_refused_at_the_token_past_the_limit(tmp_path, capsys):
    text = "var x = " + " + ".join(["1"] * 100_000) + ";\nP() = a -> P();\n"
    err, _ = refused(text, tmp_path, capsys)
    # tokens: var, x, =, then "1" and "+" in turn, two characters apart: the 100,001st is a "1"
    assert at(err) == (1, 1 + len("var x = ") + 2 * (100_001 - 4)) and LARGE in err.message
    assert "a list of plain numbers counts as one" in err.message


def ifs(n: int) -> str:
    body = "Skip"
    for i in range(n):
        body = f"if (x == {i % 3}) {{ {body} }} else {{ a -> Skip }}"
    return "var x = 0;\nP() = " + body + ";\n"


def nth(text: str, what: str, n: int, start: int = 0) -> int:
    """The offset of the ``n``-th (1-based) ``what`` in ``text`` from ``start``."""
    for _ in range(n):
        start = text.index(what, start) + 1
    return start - 1


IFS = ifs(20_000)
# 20,000 nested levels of four kinds, and the offset of the token that opens level 3,001
LEVELS = {
    "prefixes": ("P() = " + " -> ".join(["a"] * 20_000) + " -> Skip;\n", lambda t: nth(t, "->", 3_001)),
    "sequence": ("P() = " + "; ".join(["a -> Skip"] * 20_000) + ";\n", lambda t: nth(t, "->", 3_001)),
    "ifs": (IFS, lambda t: t.index("(", nth(t, "{", 3_000))),  # 3,000 braces open, then an if's '('
    "parallel": ("P() = " + "(a -> Skip || " * 20_000 + "Skip" + ")" * 20_000 + ";\n", lambda t: nth(t, "->", 3_000)),
}


@pytest.mark.parametrize("kind", sorted(LEVELS))
def test_20000_nested_levels_are_refused_at_the_token_that_opens_level_3001(kind, tmp_path, capsys):
    text, offset = LEVELS[kind]
    err, _ = refused(text, tmp_path, capsys)
    assert DEEP in err.message
    assert at(err) == where(text, offset(text))


@pytest.mark.parametrize("kind", sorted(LEVELS))
def test_the_nesting_limit_is_inclusive(kind, monkeypatch):
    """At the limit a text parses; one level more is refused (a small limit keeps this fast)."""
    monkeypatch.setattr(parser, "MAX_NESTING", 40)
    make = {
        "prefixes": lambda n: "P() = " + " -> ".join(["a"] * n) + " -> Skip;\n",
        "sequence": lambda n: "P() = " + "; ".join(["a -> Skip"] * n) + ";\n",
        "parallel": lambda n: "P() = " + "(a -> Skip || " * n + "Skip" + ")" * n + ";\n",
        "ifs": lambda n: ifs(n),
    }[kind]
    deepest = {"prefixes": 40, "sequence": 40, "parallel": 39, "ifs": 39}[kind]
    parse_model(make(deepest))
    with pytest.raises(ParseError, match="nested more than 40 levels deep"):
        parse_model(make(deepest + 1))


def test_chains_end_at_a_choice_a_comma_and_a_declaration(monkeypatch):
    monkeypatch.setattr(parser, "MAX_NESTING", 10)
    branches = " [] ".join(f"e{i} -> f -> g -> Skip" for i in range(50))  # 50 chains of 3 in one choice
    decls = "".join(f"var v{i} = ((({i})));\n" for i in range(50))  # 3 brackets each, closed each time
    steps = "".join(f"Q{i}() = a -> b -> c -> Skip;\n" for i in range(50))
    model = parse_model(decls + steps + f"P() = {branches};\nR() = a -> b -> Skip || c -> d -> Skip;\n")
    assert len(model.processes) == 52
    with pytest.raises(ParseError, match="nested more than 10 levels"):
        parse_model("P() = " + " -> ".join(["a"] * 11) + " -> Skip;\n")


def test_the_token_limit_is_inclusive_and_counts_a_number_list_as_one(monkeypatch):
    monkeypatch.setattr(parser, "MAX_TOKENS", 15)
    text = "var a = [1, 2, 3, 4, 5, 6, 7, 8];\nP() = a -> P();\n"  # 5 + 10 tokens: '[...]' is one
    assert len(parser.scan(text)) == 15
    parse_model(text)
    with pytest.raises(ParseError, match="more than 15 tokens") as err:
        parse_model(text + "Q() = b -> Q();")
    assert at(err.value) == (3, 1)


def test_a_text_past_both_limits_gets_the_first_one_it_breaks():
    # 60,000 open brackets are past the token limit as well; the nesting, at bracket 3,001, comes first
    with pytest.raises(ParseError, match=DEEP) as err:
        parse_model("var x = " + "(" * 60_000 + "1" + ")" * 60_000 + ";\n")
    assert at(err.value) == (1, len("var x = ") + 3_001)


def test_expressions_given_alone_are_checked_too():
    from gravitas_smt.csp import parse_expr

    with pytest.raises(ParseError, match=DEEP):
        parse_expr("(" * 4_000 + "1" + ")" * 4_000)
