"""Benchmark of the CSP# front end: the largest corpus models, and the bad inputs of issue 15.

Run: ``python experiments/bench_parse.py [--runs 5] [--only corpus|bad|limits|sweep] [--baseline DIR]``.

* corpus: each run is a fresh Python process that loads the model twice
  (``gravitas_smt.csp.load_model``: parse, includes, scope checks); the first load
  pays for building the grammar's parser, the second does not. Wall and CPU
  seconds (``time.process_time``) of each load. With ``--baseline DIR`` (another
  checkout of the project, e.g. ``git archive REV | tar -x -C DIR``) the same runs
  of DIR's code alternate with this one's, and the ratio of the medians is printed.
* bad: issue 15's cases, each in a fresh process after one warm-up parse:
  the 100x100 maze with one token deleted (early, middle and late in its
  10,000-cell table, and the table's closing ``]``), 50,000 nested parentheses,
  a 100,000-term sum and 20,000 nested levels of four kinds. The seconds until
  ``parse_model`` answers (a ParseError for all of them), and its message.
* sweep (only with ``--only sweep``): the maze with one token deleted, for every
  token outside its table and every ``--step``-th inside, in one process: how
  many, the median and worst seconds, and any answer that is not a GravitasError.
* limits: the worst texts the limits still admit (``csp.parser.MAX_TOKENS``,
  ``MAX_NESTING``), which parse: how long an accepted input can take.

Prints the median and the worst over the runs. Time goes here, where the load of
the machine is visible in the spread, not into tests (tests/csp/test_parse_limits.py
checks the messages and positions).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAZES = REPO.parent / "shared" / "corpus" / "pat" / "GamerNato+2022-3806ICT-Group-Assignment"
MAZE = MAZES / "mazes" / "100x100_0.csp"
MODELS = {
    "maze100x100_0": MAZE,
    "maze50x50_0": MAZES / "mazes" / "50x50_0.csp",
    "Part2": MAZES / "Code" / "Part2.csp",
}

CHILD = """
import json, sys, time
from gravitas_smt.csp import load_model
out = []
for _ in range(2):
    t, c = time.perf_counter(), time.process_time()
    load_model(sys.argv[1])
    out.append((time.perf_counter() - t, time.process_time() - c))
print(json.dumps(out))
"""


def _maze_without(pattern: str, nth: int) -> str:
    text = MAZE.read_text()
    m = list(re.finditer(pattern, text))[nth]
    return text[: m.start(1)] + text[m.end(1) :]


def _ifs(n: int) -> str:
    body = "Skip"
    for i in range(n):
        body = f"if (x == {i % 3}) {{ {body} }} else {{ a -> Skip }}"
    return "var x = 0;\nP() = " + body + ";\n"


def _chain(n: int) -> str:
    return "P() = " + " -> ".join(["a"] * n) + " -> Skip;\n"


def _seq(n: int) -> str:
    return "P() = " + "; ".join(["a -> Skip"] * n) + ";\n"


def _par(n: int) -> str:
    return "P() = " + "(a -> Skip || " * n + "Skip" + ")" * n + ";\n"


def _sum(n: int) -> str:
    return "var x = " + " + ".join(["1"] * n) + ";\nP() = a -> P();\n"


BAD = {
    "maze, cell 5 deleted": lambda: _maze_without(r",(\d)(?=,)", 5),
    "maze, cell 4000 deleted": lambda: _maze_without(r",(\d)(?=,)", 4_000),
    "maze, cell 9800 deleted": lambda: _maze_without(r",(\d)(?=,)", 9_800),
    "maze, table's ] deleted": lambda: _maze_without(r"1,1\s*(\])\s*;", 0),
    "50,000 ( in an expression": lambda: "var x = " + "(" * 50_000 + "1" + ")" * 50_000 + ";\n",
    "50,000 ( in a process": lambda: "P() = " + "(" * 50_000 + "Skip" + ")" * 50_000 + ";\n",
    "100,000-term sum": lambda: _sum(100_000),
    "20,000 prefixes": lambda: _chain(20_000),
    "20,000 sequenced": lambda: _seq(20_000),
    "20,000 nested ifs": lambda: _ifs(20_000),
    "20,000 nested ||": lambda: _par(20_000),
}

LIMITS = {  # the worst the limits admit: these parse
    "49,990-term sum": lambda: _sum(49_990),  # ~100,000 tokens
    "2,999 prefixes": lambda: _chain(2_999),
    "2,999 sequenced": lambda: _seq(2_999),
    "2,999 nested ifs": lambda: _ifs(2_999),  # ~48,000 tokens
    "2,999 nested ||": lambda: _par(2_999),
}


def child(group: str, name: str) -> None:
    """In a fresh process: one warm-up parse, then the case; prints seconds and outcome."""
    sys.path.insert(0, str(REPO))
    from gravitas_smt.csp import parse_model
    from gravitas_smt.errors import GravitasError

    parse_model("P() = a -> P();")
    text = {**BAD, **LIMITS}[name]()
    t, c = time.perf_counter(), time.process_time()
    try:
        parse_model(text, "case.csp")
        outcome = "parses"
    except GravitasError as exc:
        outcome = str(exc).splitlines()[0]
    print(json.dumps([time.perf_counter() - t, time.process_time() - c, outcome]))


def one_run(path: Path, repo: Path = REPO) -> list[tuple[float, float]]:
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(path)],
        cwd=repo,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(repo)},
    )
    return json.loads(done.stdout)


def one_case(group: str, name: str) -> tuple[float, float, str]:
    done = subprocess.run(
        [sys.executable, __file__, "--child", group, name],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
        timeout=900,
    )
    return tuple(json.loads(done.stdout))  # type: ignore[return-value]


def corpus(runs: int, baseline: Path | None) -> None:
    head = f"{'model':16} {'load':5} {'code':9} {'wall median':>11} {'worst':>7} {'cpu median':>10} {'worst':>7}"
    print(head, end="")
    print(f"  ({runs} runs" + (", alternating with the baseline)" if baseline else ")"))
    for name, path in MODELS.items():
        if not path.is_file():
            print(f"{name:16} missing: {path}")
            continue
        res: dict[str, list] = {"this": [], "baseline": []}
        for _ in range(runs):
            res["this"].append(one_run(path))
            if baseline:
                res["baseline"].append(one_run(path, baseline))
        for i, label in enumerate(("cold", "warm")):
            med = {}
            for code, rs in res.items():
                if not rs:
                    continue
                wall = [r[i][0] for r in rs]
                cpu = [r[i][1] for r in rs]
                med[code] = statistics.median(cpu)
                print(
                    f"{name:16} {label:5} {code:9} {statistics.median(wall):10.2f}s {max(wall):6.2f}s "
                    f"{statistics.median(cpu):9.2f}s {max(cpu):6.2f}s"
                )
            if baseline:
                print(f"{'':16} {label:5} {'ratio':9} this / baseline cpu median: {med['this'] / med['baseline']:.2f}")


def cases(group: str, table: dict, runs: int) -> None:
    print(f"\n{group}: seconds until parse_model answers ({runs} fresh processes, after a warm-up parse)")
    print(f"{'case':26} {'wall median':>11} {'worst':>6} {'cpu median':>10} {'worst':>6}  answer")
    for name in table:
        if name.startswith("maze") and not MAZE.is_file():
            print(f"{name:26} missing: {MAZE}")
            continue
        res = [one_case(group, name) for _ in range(runs)]
        wall, cpu = [r[0] for r in res], [r[1] for r in res]
        answer = res[0][2]
        if len(answer) > 70:
            answer = answer[:67] + "..."
        print(
            f"{name:26} {statistics.median(wall):10.2f}s {max(wall):5.2f}s {statistics.median(cpu):9.2f}s "
            f"{max(cpu):5.2f}s  {answer}",
            flush=True,
        )


def sweep(step: int) -> None:
    sys.path.insert(0, str(REPO))
    from gravitas_smt.csp import parse_model
    from gravitas_smt.errors import GravitasError

    text = MAZE.read_text()
    toks = re.findall(r"\w+|\s+|.", text, re.S)
    first, last = text.index("= [") + 3, text.index("];")
    chosen, pos = [], 0
    for i, tok in enumerate(toks):
        if not tok.isspace() and (not first <= pos < last or i % step == 0):
            chosen.append(i)
        pos += len(tok)
    parse_model("P() = a -> P();")
    times, worst, crashes, parsed = [], (0.0, ""), [], 0
    for i in chosen:
        mutated = "".join(toks[:i] + toks[i + 1 :])
        t = time.perf_counter()
        try:
            parse_model(mutated, str(MAZE))
            parsed += 1
        except GravitasError:
            pass
        except Exception as exc:  # noqa: BLE001 - what the sweep looks for
            crashes.append(f"token {i} {toks[i]!r}: {type(exc).__name__}: {exc}")
        dt = time.perf_counter() - t
        times.append(dt)
        worst = max(worst, (dt, f"token {i} {toks[i]!r}"))
    print(
        f"\nsweep: {MAZE.name} with one token deleted, {len(chosen)} cases (every token outside the table, "
        f"one in {step} inside): median {statistics.median(times):.2f}s, worst {worst[0]:.2f}s ({worst[1]}), "
        f"{parsed} still parse, {len(crashes)} crashed"
    )
    for c in crashes:
        print("  " + c)


def main() -> int:
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        child(sys.argv[2], sys.argv[3])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="fresh processes per model or case (default 5)")
    ap.add_argument("--only", choices=["corpus", "bad", "limits", "sweep"], help="one part only")
    ap.add_argument("--step", type=int, default=41, help="sweep: every STEP-th token of the table (default 41)")
    ap.add_argument("--baseline", type=Path, help="another checkout whose corpus loads run beside this one's")
    args = ap.parse_args()
    if args.only in (None, "corpus"):
        corpus(args.runs, args.baseline)
    if args.only in (None, "bad"):
        cases("bad", BAD, args.runs)
    if args.only in (None, "limits"):
        cases("limits", LIMITS, args.runs)
    if args.only == "sweep":
        sweep(args.step)
    return 0


if __name__ == "__main__":
    sys.exit(main())
