"""Mutated real inputs: only GravitasError escapes the loaders; the CLI answers 0/1/2 with a message.

Strategies mutate real models (the PAT corpus and ``examples/``) and mission
files: delete, repeat or replace a token (by one of the file's own or a
hostile one: huge numbers, deep brackets, imports, long include names),
set a byte, truncate; for JSON, replace a decoded value by a hostile one
(bounded recursive values), delete a key, or nest it deeply. The fast tier
draws a few examples per property, the slow tier many more;
``experiments/fuzz.py`` runs thousands and prints the counts.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

from conftest import CORPUS, EXAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.errors import GravitasError
from gravitas_smt.mission import load_mission
from tests._twins import slow_twin

MODELS = sorted(CORPUS.rglob("*.csp"))[::7] + sorted(EXAMPLES.rglob("*.csp"))
MISSIONS = sorted((EXAMPLES / "missions").glob("*.json"))

HOSTILE = [
    "99999999999999999999", "-1", "(", ")", "[", "]", "{", "}", ";", "->", "[]", "|||",
    '#include "' + "a" * 300 + '.csp";', '#include "/dev/zero";', '#import "os";',
    "call(system, 1)", "(" * 100, "1" + "0" * 5000, "#define N 99999999999999999999;",
    "var a[N];", "\x00", "\ufeff", "Skip", "Stop",
    "(" * 4_000, "a -> " * 4_000, ",,",  # past the parser's nesting limit; a broken number list
]


@st.composite
def mutated_model(draw) -> tuple[Path, str]:
    src = draw(st.sampled_from(MODELS))
    text = src.read_text(encoding="utf-8", errors="replace")
    tokens = re.findall(r"\w+|\s+|.", text, re.S)
    if not tokens:
        return src, draw(st.sampled_from(HOSTILE))
    i = draw(st.integers(0, len(tokens) - 1))
    op = draw(st.sampled_from(["delete", "repeat", "own", "hostile", "truncate"]))
    if op == "delete":
        tokens[i] = ""
    elif op == "repeat":
        tokens[i] *= draw(st.integers(2, 40))
    elif op == "own":
        tokens[i] = draw(st.sampled_from(tokens))
    elif op == "hostile":
        tokens[i] = draw(st.sampled_from(HOSTILE))
    else:
        tokens = tokens[:i]
    return src, "".join(tokens)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**30), 10**30) | st.just(10**400)
    | st.floats(allow_nan=True) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=8,
)


@st.composite
def mutated_mission(draw) -> str:
    src = draw(st.sampled_from(MISSIONS))
    data = json.loads(src.read_text())
    paths = []

    def walk(v, path):
        paths.append(path)
        for k, x in (v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()):
            walk(x, (*path, k))

    walk(data, ())
    path = draw(st.sampled_from(paths[1:]))
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    op = draw(st.sampled_from(["replace", "delete", "deep"]))
    if op == "delete":
        del parent[path[-1]]
    elif op == "deep":
        parent[path[-1]] = "__DEEP__"
        depth = draw(st.sampled_from([10, 70, 3000]))
        return json.dumps(data).replace('"__DEEP__"', "[" * depth + "]" * depth)
    else:
        parent[path[-1]] = draw(json_values)
    return json.dumps(data)


def only_gravitas_errors(fn) -> None:
    try:
        fn()
    except GravitasError as exc:
        assert str(exc)  # a message, never an empty one


def cli(argv) -> tuple[int, str]:
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue()


def model_property(case) -> None:
    src, text = case
    only_gravitas_errors(lambda: parse_model(text, str(src), base_dir=src.parent))
    fd, name = tempfile.mkstemp(suffix=".csp", dir=None)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", errors="surrogatepass") as fh:
            fh.write(text)
        code, err = cli(["parse", name])
        assert code in (0, 2) and "Traceback" not in err
        assert code == 0 or err.startswith("error: ")
    finally:
        os.unlink(name)


def mission_property(text: str) -> None:
    fd, name = tempfile.mkstemp(suffix=".json")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        only_gravitas_errors(lambda: load_mission(name))
        code, err = cli(["mission", "to-csp", name, "--level", "2"])
        assert code in (0, 2) and "Traceback" not in err
        assert code == 0 or err.startswith("error: ")
    finally:
        os.unlink(name)


SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def test_the_inputs_are_there(corpus_dir):
    assert len(MODELS) > 20 and MISSIONS


@settings(max_examples=12, **SETTINGS)
@given(mutated_model())
def test_mutated_models_fast(case):
    model_property(case)


@settings(max_examples=5, **SETTINGS)
@given(mutated_mission())
def test_mutated_missions_fast(text):
    mission_property(text)


test_mutated_models_slow = slow_twin(test_mutated_models_fast, max_examples=200, name="test_mutated_models_slow")


test_mutated_missions_slow = slow_twin(test_mutated_missions_fast, max_examples=150, name="test_mutated_missions_slow")


def test_a_plan_of_a_mutated_mission_under_a_small_timeout_exits_cleanly(tmp_path):
    m = json.loads((EXAMPLES / "missions" / "case-study.json").read_text())
    m["areas"][0]["reward"] = 10**12  # the largest allowed
    f = tmp_path / "m.json"
    f.write_text(json.dumps(m))
    for engine in ("smt", "maxsat", "heuristic"):
        code, err = cli(["plan", str(f), "--level", "2", "--engine", engine, "--timeout", "1"])
        assert code in (0, 1) and "Traceback" not in err, (engine, err)
