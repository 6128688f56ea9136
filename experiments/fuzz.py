"""Fuzz the loaders with mutated real inputs: only GravitasError may escape, within a time limit.

Run: ``python experiments/fuzz.py [--models 3000] [--json 1500] [--seed 0] [--limit 10]``.
Models are the PAT corpus (``../shared/corpus/pat``) and ``examples/**/*.csp``;
JSON files are ``examples/**/*.json`` (missions and worlds). Each mutation
deletes, duplicates or replaces a token, flips or inserts bytes, truncates,
or (JSON) replaces a decoded value with a hostile one (huge numbers, deep
nesting, wrong types, missing keys). A model is read with
:func:`gravitas_smt.csp.parse_model` as its original file (includes resolved beside it;
nothing is written into the corpus);
a JSON file with :func:`load_mission` (or :func:`load_world`) and, when it
loads, its Level 2 model is built. Outcomes: loaded, refused cleanly (a
GravitasError), crashed (any other exception: listed with its mutation) or
over time (past ``--limit`` seconds, stopped by an alarm). Prints the counts
and every crash; exit 1 when anything crashed or ran over.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT.parent / "shared" / "corpus" / "pat"
sys.path.insert(0, str(ROOT))

from gravitas_smt.errors import GravitasError  # noqa: E402

TOKEN = re.compile(r"\w+|\s+|.", re.S)

#: replacement tokens that stress limits (sizes, depth, imports, includes, numbers)
HOSTILE_TOKENS = [
    "99999999999999999999", "-99999999999999999999", "0", "-1", "2147483648", "(", ")", "[", "]",
    "{", "}", ";", "->", "||", "|||", "[]", "<>", '#include "' + "a" * 300 + '.csp";',
    '#include "/dev/zero";', '#import "os";', '#import "PAT.Lib.Set";', "call(system, 1)",
    "(" * 200, "1" + "0" * 5000, "#define N 99999999999999999999;", "var a[N];", "\x00", "\ufeff",
    "Skip", "Stop", "tau", "while (true) {}", "#assert P() deadlockfree;", "x:{0..99999999}@",
    # past the parser's limits (csp.parser.MAX_NESTING, MAX_TOKENS) and a broken number list
    "(" * 4_000, "a -> " * 4_000, "a -> Skip; " * 4_000, " + 1" * 60_000, ",,",
]

HOSTILE_VALUES = [
    10**400, -(10**30), 1e308, -1, 0, 2**63, "", "x" * 10_000, None, True, [], {}, [[[[[]]]]],
    {"a": {"b": {"c": []}}}, [0] * 1000, "NaN",
]


def text_mutation(text: str, rnd: random.Random) -> tuple[str, str]:
    """A mutated text and a short description of the mutation."""
    toks = TOKEN.findall(text)
    if not toks:
        return rnd.choice(HOSTILE_TOKENS), "empty file replaced"
    i = rnd.randrange(len(toks))
    kind = rnd.choice(["delete", "duplicate", "replace-own", "replace-hostile", "bytes", "truncate"])
    if kind == "delete":
        desc = f"delete token {i} {toks[i][:30]!r}"
        toks[i] = ""
    elif kind == "duplicate":
        n = rnd.choice([2, 3, 50])
        desc = f"repeat token {i} {toks[i][:30]!r} x{n}"
        toks[i] = toks[i] * n
    elif kind == "replace-own":
        new = rnd.choice(toks)
        desc = f"replace token {i} {toks[i][:30]!r} by {new[:30]!r}"
        toks[i] = new
    elif kind == "replace-hostile":
        new = rnd.choice(HOSTILE_TOKENS)
        desc = f"replace token {i} {toks[i][:30]!r} by {new[:40]!r}"
        toks[i] = new
    elif kind == "bytes":
        data = bytearray("".join(toks).encode("utf-8", "surrogatepass"))
        k = rnd.randrange(max(1, len(data)))
        b = rnd.randrange(256)
        desc = f"byte {k} set to {b:#04x}"
        if data:
            data[k] = b
        return data.decode("utf-8", "replace"), desc
    else:
        cut = rnd.randrange(len(text) + 1)
        return text[:cut], f"truncate at {cut}"
    return "".join(toks), desc


def json_mutation(raw: str, rnd: random.Random) -> tuple[str, str]:
    if rnd.random() < 0.3:
        return text_mutation(raw, rnd)
    data = json.loads(raw)
    paths: list[tuple] = []

    def walk(v, path):
        paths.append(path)
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, (*path, k))
        elif isinstance(v, list):
            for k, x in enumerate(v):
                walk(x, (*path, k))

    walk(data, ())
    path = rnd.choice(paths[1:] or [()])
    kind = rnd.choice(["replace", "replace", "delete", "deep"])
    if not path:
        return json.dumps(rnd.choice(HOSTILE_VALUES)), "replace the whole document"
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    if kind == "delete":
        if isinstance(parent, dict):
            del parent[key]
        else:
            parent.pop(key)
        desc = f"delete {path}"
    elif kind == "deep":
        depth = rnd.choice([50, 100, 5000])
        desc = f"{path} nested {depth} deep"
        text = json.dumps(data)
        marker = json.dumps(parent[key])
        parent[key] = "__DEEP__"
        text = json.dumps(data).replace('"__DEEP__"', "[" * depth + marker + "]" * depth, 1)
        return text, desc
    else:
        v = rnd.choice(HOSTILE_VALUES)
        parent[key] = v
        desc = f"{path} = {str(v)[:40]}"
    return json.dumps(data), desc


class OverTime(Exception):
    pass


def _alarm(signum, frame):
    raise OverTime()


def run_one(fn, limit: float) -> tuple[str, str]:
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        fn()
        return "loaded", ""
    except OverTime:
        return "over time", ""
    except GravitasError:
        return "refused", ""
    except RecursionError as exc:  # deserves a GravitasError too: a crash
        return "crashed", f"RecursionError: {exc}"
    except Exception as exc:  # noqa: BLE001 - any other exception is what this script looks for
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return "crashed", f"{type(exc).__name__}: {str(exc)[:120]} ({Path(tb.filename).name}:{tb.lineno})"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", type=int, default=300)
    ap.add_argument("--json", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--limit", type=float, default=10.0, help="seconds per input before it counts as over time")
    args = ap.parse_args(argv)

    from gravitas_smt.csp import parse_model
    from gravitas_smt.mission import load_mission
    from gravitas_smt.mission.build import mission_model
    from gravitas_smt.sim.world import load_world

    rnd = random.Random(args.seed)
    models = sorted(CORPUS.rglob("*.csp")) + sorted((ROOT / "examples").rglob("*.csp"))
    jsons = sorted((ROOT / "examples").rglob("*.json"))
    if not models or not jsons:
        print(f"no inputs: corpus at {CORPUS}?", file=sys.stderr)
        return 2
    counts: dict[str, dict[str, int]] = {"models": {}, "json": {}}
    crashes: list[str] = []
    slowest = (0.0, "")
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for kind, n in (("models", args.models), ("json", args.json)):
            for i in range(n):
                src = rnd.choice(models if kind == "models" else jsons)
                raw = src.read_text(encoding="utf-8", errors="replace")
                text, desc = (text_mutation if kind == "models" else json_mutation)(raw, rnd)
                target = Path(tmp) / f"{i}-{src.name}"
                if kind == "json":
                    target.write_text(text, encoding="utf-8", errors="surrogatepass")

                def work(target=target, src=src, text=text, kind=kind):
                    if kind == "models":
                        # as the original file (never written into the shared corpus): its
                        # includes resolve beside it
                        parse_model(text, str(src), base_dir=src.parent)
                    elif "world" in src.name or "world" in str(src.parent):
                        load_world(target)
                    else:
                        mission_model(load_mission(target), 2)

                t0 = time.perf_counter()
                outcome, detail = run_one(work, args.limit)
                target.unlink(missing_ok=True)
                dt = time.perf_counter() - t0
                if dt > slowest[0]:
                    slowest = (dt, f"{src.name}: {desc}")
                counts[kind][outcome] = counts[kind].get(outcome, 0) + 1
                if outcome in ("crashed", "over time"):
                    crashes.append(f"[{kind} #{i}] {outcome}: {src.relative_to(src.parents[1])}: {desc} -> {detail}")
    total = time.perf_counter() - t_start
    print(f"fuzz seed {args.seed}, limit {args.limit:g} s per input, {total:.0f} s in all")
    for kind in ("models", "json"):
        c = counts[kind]
        tried = sum(c.values())
        print(f"{kind:7} tried {tried:5}  loaded {c.get('loaded', 0):5}  refused cleanly {c.get('refused', 0):5}  "
              f"crashed {c.get('crashed', 0):3}  over time {c.get('over time', 0):3}")
    print(f"slowest input: {slowest[0]:.2f} s ({slowest[1][:150]})")
    for line in crashes:
        print(line)
    return 1 if crashes else 0


if __name__ == "__main__":
    sys.exit(main())
