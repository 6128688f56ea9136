"""How many random GTNs get a complete plan-length bound (:mod:`gravitas_smt.encode.task_bound`), and do the
engines agree on them.

The GTNs are the fourth user audit's (docs/decisions/2026-12-18-user-audit-4.md, "What was tried and held"):
``gravitas-gtn/1`` documents with once-flags, up- and down-counters written three ways, positions with cost
tables, state-dependent amounts and rewards, produced resources, every conversion kind, an ordered group under
the unordered root, a root with a guard and an effect, critical and resource goals. :func:`doc` is its
generator: variant ``"a"`` the first (seeds 100-499 there), ``"b"`` the second (seeds 5100-5399), so
``--audit`` is exactly its 700 GTNs. Run it with ``PYTHONPATH`` at the code to measure (a base checkout beside
the new one); the generator imports nothing of the package.

    PYTHONPATH=$PWD python experiments/task_bound_census.py --audit --sound 60  # every bound vs every attempt
    PYTHONPATH=$PWD python experiments/task_bound_census.py --audit --engines --timeout 10 --only-complete \
        --changed base.jsonl  # only the GTNs whose bound the change moved
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from collections import Counter

KINDS = [("linear", [1.0]), ("linear", [0.5, 1.0]), ("power", [1.0, 1.2]), ("power", [2.0, 1.0]),
         ("exponential", [1.0, 0.3]), ("logarithmic", [2.0, 1.0]), ("logistic", [10.0, 0.5, 3.0])]

AUDIT = [("a", s) for s in range(100, 500)] + [("b", s) for s in range(5100, 5400)]


def doc(rng: random.Random, variant: str = "b") -> dict:
    """A random ``gravitas-gtn/1`` document (the audit's generator; ``variant`` ``"a"`` has no down-counter,
    no negative reward and no resource goal)."""
    b = variant in ("b", "c", "d")
    c = variant in ("c", "d")

    def ge(x: str, k: int, i: int) -> str:  # x >= k; variant d writes it strictly, x > k - 1 or k - 1 < x
        if variant != "d":
            return f"{x} >= {k}"
        return f"{x} > {k - 1}" if i % 2 == 0 else f"{k - 1} < {x}"

    n = rng.randint(1, 4)
    res = []
    for r in ["energy", "time"][:rng.randint(0, 2)]:
        k, p = rng.choice(KINDS)
        res.append({"name": r, "initial": rng.randint(3, 20), "conversion": {"kind": k, "params": p}})
    variables = [{"name": "done", "init": [0] * n, "lo": 0, "hi": 1}]
    cnt = rng.random() < 0.5
    if cnt:
        variables.append({"name": "c", "init": 0, "lo": 0, "hi": 9})
        if b:
            variables.append({"name": "k", "init": rng.randint(2, 5), "lo": -3, "hi": 9})
    pos = rng.random() < 0.4
    consts = {}
    if pos:
        variables.append({"name": "pos", "init": 0, "lo": 0, "hi": n})
        consts["D"] = [[rng.randint(0, 5) for _ in range(n + 1)] for _ in range(n + 1)]
    tasks, names = [], []
    for i in range(n):
        t = {"name": f"t{i}"}
        guard = [f"done[{i}] == 0"] if rng.random() < 0.8 else []
        effect = [f"done[{i}] = 1;"] if guard else []
        if pos:
            effect.append(f"pos = {i + 1};")
        if rng.random() < 0.3 and res:
            guard.append(ge(res[0]["name"], rng.randint(1, 6), i))
        twice = c and res and rng.random() < 0.35  # spends res[0] by hand beside its consumes, no flag
        if twice:
            j = rng.randint(1, 3)
            guard, effect = [ge(res[0]["name"], j, i)], [f"{res[0]['name']} -= {j};"]
        if guard == [] and not cnt:
            guard = [f"done[{i}] == 0"]
            effect.insert(0, f"done[{i}] = 1;")
        if not any("done" in g for g in guard) and cnt and not twice:
            if not b or rng.random() < 0.5:
                guard.append(f"c < {rng.randint(1, 4)}")
                effect.append(rng.choice(["c += 1;", "c = c + 1;", "c += 2;"]))
            else:
                guard.append(ge("k", rng.randint(1, 3), i))
                effect.append(rng.choice(["k -= 1;", "k = k - 1;", "k -= 2;"]))
        t["guard"] = " && ".join(guard) if guard else "true"
        t["effect"] = " ".join(effect)
        cons = {}
        for r in res:
            if rng.random() < 0.7:
                if pos and rng.random() < 0.5:
                    cons[r["name"]] = f"D[pos][{i + 1}] + {rng.randint(0, 2)}"
                else:
                    cons[r["name"]] = rng.randint(0, 6)
        if twice:
            cons[res[0]["name"]] = rng.randint(1, 4)
            if variant == "d":  # spent by hand instead: the strict guard is then its only guard on res[0]
                t["effect"] += f" {res[0]['name']} -= {cons.pop(res[0]['name'])};"
        if cons:
            t["consumes"] = cons
        if res and rng.random() < 0.15:
            t["produces"] = {res[-1]["name"]: rng.randint(1, 3)}
        lo = -5 if b else 0
        t["reward"] = rng.randint(lo, 15) if rng.random() < 0.8 else f"{rng.randint(1, 5)} * (done[{(i + 1) % n}] + 1)"
        tasks.append(t)
        names.append(t["name"])
    root = {"name": "main", "subtasks": names}
    if c and n >= 3 and rng.random() < 0.5:  # seq = grp; t2 with grp unordered over t0, t1, all needing u == 0
        variables.append({"name": "u", "init": 0, "lo": 0, "hi": 1})
        for t in tasks[:2]:
            t["guard"] = "u == 0" if t["guard"] == "true" else f"u == 0 && {t['guard']}"
        tasks.append({"name": "grp", "subtasks": names[:2], "guard": "u == 0", "effect": "u = 1;"})
        tasks.append({"name": "seq", "subtasks": ["grp", names[2]], "ordered": True})
        root["subtasks"] = ["seq", *names[3:]]
    elif n >= 2 and rng.random() < 0.3:
        tasks.append({"name": "grp", "subtasks": names[:2], "ordered": True})
        root["subtasks"] = ["grp", *names[2:]]
    if rng.random() < 0.2:
        root["guard"] = "done[0] == 1"
        root["effect"] = "fin = 1;"
        variables.append({"name": "fin", "init": 0, "lo": 0, "hi": 1})
    tasks.append(root)
    d = {"format": "gravitas-gtn/1", "root": "main", "variables": variables, "resources": res, "tasks": tasks}
    if consts:
        d["consts"] = consts
    if rng.random() < 0.4:
        k = rng.randrange(n)
        d["goals"] = {"g": f"done[{k}] == 1"}
        if rng.random() < 0.7:
            d["critical"] = ["g"]
        else:
            d["goal"] = "g"
    if b and res and rng.random() < 0.2:
        d["goal"] = f"{res[0]['name']} >= {rng.randint(1, 8)}"
    if rng.random() < 0.15:
        d["goal"] = "fin == 1" if any(v["name"] == "fin" for v in variables) else "done[0] == 1"
    return d


def exceeded(g, bound, cap: int = 14) -> list[str] | None:
    """Where the attempts of ``g``'s root exceed ``bound`` (a :class:`~gravitas_smt.encode.task_bound.TaskBound`
    with a horizon): every attempt with up to one event more than the per-task bounds allow in all, enumerated
    exactly (:func:`~gravitas_smt.gtn.semantics.executions`), so a shortest violating attempt is among them.
    ``[]``: never exceeded; None: not checked (more than ``cap`` events, labels shared, or a model fault)."""
    from gravitas_smt.errors import ModelError
    from gravitas_smt.gtn.semantics import executions, resolve
    from gravitas_smt.lang.ast import TRUE

    r = resolve(g)
    by_label = {t.label: n for n, t in r.tasks.items() if n in bound.executions}
    most = sum(bound.executions.values())
    if len(by_label) != len(bound.executions) or most + 1 > cap:
        return None
    counted = {n for n in bound.executions if r.tasks[n].guard != TRUE or r.tasks[n].effect.stmts}
    try:
        traces = executions(g, most + 1, complete=False)
    except ModelError:
        return None
    out = []
    for tr in traces:
        runs = Counter(by_label[e] for e in tr)
        out += [f"{n} x{k} > {bound.executions[n]}: {tr}" for n, k in runs.items() if k > bound.executions[n]]
        if sum(runs[n] for n in counted) > bound.horizon:
            out.append(f"{sum(runs[n] for n in counted)} steps > horizon {bound.horizon}: {tr}")
    return out


def _engine(g, engine: str, timeout: float) -> tuple[str, int | None]:
    from gravitas_smt.errors import GravitasError
    from gravitas_smt.gtn_plan import plan_gtn

    try:
        r = plan_gtn(g, engine=engine, timeout=timeout)
        return r.status.value, r.lambda_
    except GravitasError as exc:
        return "error", None if "no complete bound" not in str(exc) else -1


def _against(base: str, argv: list[str]) -> int:
    """The census of this tree and of ``base``, each in its own process (its own ``PYTHONPATH``), GTN by GTN."""
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    i = argv.index("--against")
    rest = argv[:i] + argv[i + 2:]
    rows = {}
    for name, path in (("base", base), ("new", str(Path(__file__).resolve().parents[1]))):
        with tempfile.NamedTemporaryFile("r", suffix=".jsonl") as f:
            env = {**os.environ, "PYTHONPATH": path}
            out = subprocess.run([sys.executable, __file__, *rest, "--jsonl", f.name], env=env, check=True,
                                 capture_output=True, text=True).stdout
            print(f"{name} ({path}):", out.strip(), flush=True)
            rows[name] = {r["seed"]: r for r in map(json.loads, f)}
    old, new = rows["base"], rows["new"]
    diff: Counter = Counter()
    for k, r in new.items():
        h0, h1 = old[k]["horizon"], r["horizon"]
        kind = ("newly complete" if h0 is None and h1 is not None else "LOST" if h1 is None and h0 is not None
                else "both incomplete" if h1 is None else "horizon lower" if h1 < h0 else
                "HORIZON HIGHER" if h1 > h0 else "same horizon, text changed" if r["reason"] != old[k]["reason"]
                else "unchanged")
        diff[kind] += 1
        if kind not in ("unchanged", "both incomplete"):
            print(f"  {k}: {kind}: {h0} -> {h1}", flush=True)
    print(json.dumps(dict(sorted(diff.items())), indent=1), flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--audit", action="store_true", help="the audit's 700 GTNs (variant a 100-499, b 5100-5399)")
    ap.add_argument("--seeds", type=int, default=0, help="else this many of --variant from --seed")
    ap.add_argument("--variant", default="b", choices="abcd",
                    help="c: b with tasks that spend a resource twice and an unordered group first in an ordered one; "
                    "d: c (the same draws) with the guards on resources and k strict (x > k - 1, k - 1 < x) "
                    "and the second spend of c's twice-spending tasks written by hand instead of as consumes")
    ap.add_argument("--against", metavar="DIR",
                    help="also run the same census with PYTHONPATH=DIR (a base tree) and compare GTN by GTN")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--engines", action="store_true", help="also plan with explicit, smt and maxsat and compare")
    ap.add_argument("--only-complete", action="store_true", help="with --engines: only GTNs with a complete bound")
    ap.add_argument("--changed", help="with --engines: only GTNs whose bound text differs from this --jsonl file's")
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--sound", type=int, default=0, metavar="CAP",
                    help="check every bound against every attempt (exceeded) where it allows at most CAP events")
    ap.add_argument("--jsonl", help="one line per GTN to this file")
    a = ap.parse_args(argv)
    from gravitas_smt.encode.task_bound import task_bound
    from gravitas_smt.gtn.load import gtn_from_dict
    from gravitas_smt.gtn.semantics import resolve

    todo = AUDIT if a.audit else [(a.variant, s) for s in range(a.seed, a.seed + a.seeds)]
    if a.against:
        return _against(a.against, [x for x in (argv if argv is not None else sys.argv[1:])])
    before = {}
    if a.changed:
        with open(a.changed) as f:
            before = {r["seed"]: r["reason"] for r in map(json.loads, f)}
    tally: Counter = Counter()
    out = open(a.jsonl, "w") if a.jsonl else None  # noqa: SIM115
    t0 = time.process_time()
    for variant, s in todo:
        g = gtn_from_dict(doc(random.Random(s), variant), f"<seed {variant}{s}>")
        b = task_bound(resolve(g))
        row = {"seed": f"{variant}{s}", "horizon": b.horizon, "reason": b.reason}
        tally["complete" if b.horizon is not None else "incomplete"] += 1
        if a.sound and b.horizon is not None:
            bad = exceeded(g, b, a.sound)
            tally["sound: not checked" if bad is None else "sound: EXCEEDED" if bad else "sound: never exceeded"] += 1
            if bad:
                print("EXCEEDED", row["seed"], bad[:3], flush=True)
        if a.engines and (b.horizon is not None or not a.only_complete) and before.get(row["seed"]) != b.reason:
            ans = {e: _engine(g, e, a.timeout) for e in ("explicit", "smt", "maxsat")}
            row["engines"] = ans
            ex = ans["explicit"]
            for e in ("smt", "maxsat"):
                st, lam = ans[e]
                if st == "optimal":
                    tally[f"{e} optimal"] += 1
                    if ex[0] == "optimal" and lam != ex[1] or ex[0] == "infeasible":
                        tally[f"{e} DISAGREES"] += 1
                        print("DISAGREE", row, flush=True)
                elif st == "infeasible":
                    tally[f"{e} infeasible"] += 1
                    if ex[0] == "optimal":
                        tally[f"{e} DISAGREES"] += 1
                        print("DISAGREE", row, flush=True)
                if ex[0] in ("optimal", "infeasible") and st == ex[0] and lam == ex[1]:
                    tally[f"{e} agrees with a proven explicit"] += 1
        if out:
            out.write(json.dumps(row) + "\n")
    if out:
        out.close()
    print(json.dumps(dict(sorted(tally.items())), indent=1), f"\n{time.process_time() - t0:.1f} s CPU", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
