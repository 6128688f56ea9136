"""Benchmark of the explicit engine: throughput, memory, and optimisation under dominance pruning.

Run: ``python experiments/bench_explicit.py [N ...] [--repeat K]`` (default N = 6, K = 1)
for the dining philosophers and the corpus grid models; ``python experiments/bench_explicit.py plan
[SEEDS]`` for the planning targets; ``python experiments/bench_explicit.py pipeline
[SEGMENTS]`` for the pipeline-inspection GTN family; ``python experiments/bench_explicit.py compare
--base DIR [--runs K] [--interleave] CELL ...`` for this tree beside another (old) one.

- dining: for each N it checks ``deadlockfree`` on the deadlock-free variant (the last
  philosopher picks the right fork first), which explores every reachable state, once
  on the compiled transition system and once on process terms, and prints states,
  transitions, seconds (wall clock of the search, of the whole check, and CPU time of
  the whole check: on a shared machine the CPU figure is the stable one), states/second,
  bytes/state and peak memory. It also checks the classic variant, whose deadlock a
  breadth-first search finds after a part of the space; then the corpus's grid models,
  return_home.csp beside PAT's throughput on it. Each check runs in a fresh interpreter
  (K times: median and worst), so no earlier run's freed memory hides its own; bytes/state
  is given three ways: ``store`` (the store's own arrays and tables, exactly), ``search
  RSS`` (the process's resident set grown during the search: the store and every cache the
  system fills while exploring) and ``process RSS`` (grown from before parsing the model
  to the end of the search: all of it).
- plan: ``gravitas plan --engine explicit`` (``planning.plan``, dominance on), breadth
  first (``bfs``, ``--no-branch-and-bound``) and by branch and bound, best first by the bound
  (``bnb``, the default where the bound applies, as on every survey), on Level 2
  with 10 and 12 areas and Level 1 with 16 areas, seeded instances of ``gravitas mission
  generate``, side by side with the exact DP oracle of the tests (``tests/oracle.py``) in
  the same process: CPU seconds of each, their ratio, median and worst over the seeds;
  every answer must agree with the oracle on Λ. An order is dropped from a cell after one
  run exceeds the limit. ``plan SEEDS [L:N ...] [--only bfs|knap|bnb[,...]]``; ``knap`` is branch
  and bound with the knapsack's bound alone (``ts.gains.ROUTE`` off: no route relaxation), for
  the before/after of docs/decisions/2026-12-17-explicit-route-bound.md.
- pipeline: ``gravitas check`` of the family's CSP# (``examples/gtn/pipeline.py``) with
  and without dominance, CPU seconds, states and peak memory.

- compare: each CELL measured in a fresh interpreter K times (default 3) on this tree and on the tree at
  ``--base DIR`` (e.g. an ``git archive`` of the start commit; this script runs there with ``PYTHONPATH=DIR``),
  the two alternating with ``--interleave``: CPU seconds of the check, median and worst of each, the ratio
  new / old (median and worst over the runs), and the answers (verdict, value, states) must be the same. A
  family row gives the median and worst over its cells of the cells' medians. Cells:
  ``chain:N`` (``[n < N] a{n = n + 1; x = x + 2; L += 1}`` with ``reaches (x >= 0) with max(L)``, no branch
  and bound: every state at one place pairwise incomparable, the quadratic case of the fourth user audit),
  ``chain-reach:N`` (the same chain, ``reaches (L >= 3 * N)``: unreachable, every state explored, no
  retiring), ``counter:N`` (``[n < N] a{n = n + 1; x = x + 2}``, ``reaches (n >= 0) with max(x)``, no dominance
  and no branch and bound: the unbounded-objective watch's worst case, a chain whose every walk is full length),
  ``front3:N`` and ``front4:N`` (``[n < N]`` moves that trade one resource for another, ``n += 1`` and +2 of one
  of 2 (3) resources, -1 of the next: every state at one place pairwise incomparable in 3 (4) dimensions, none
  dominated, ``reaches`` every resource ``>= -2N`` ``with max(a)``, no branch and bound: a front no sorted column
  cuts short), ``pipeline:SEGMENTS:SEED`` (the family's CSP#, the default branch and bound),
  ``survey:LEVEL:AREAS:SEED`` (``plan --engine explicit``), and ``pipeline-bfs``/``survey-bfs`` without
  branch and bound. ``survey:2:5:1-5`` stands for seeds 1 to 5.

A benchmark, not a test: figures vary with the load.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from gravitas_smt.csp import parse_model
from gravitas_smt.explicit.check import check_assertion


def dining(n: int, free: bool) -> str:
    last = (
        "LastPhil(i) = get.i.(i+1)%N -> get.i.i -> eat.i -> put.i.i -> put.i.(i+1)%N -> LastPhil(i);\n"
        "College() = (|| x:{0..N-2}@(Phil(x) || Fork(x))) || LastPhil(N-1) || Fork(N-1);\n"
        if free
        else "College() = || x:{0..N-1}@(Phil(x) || Fork(x));\n"
    )
    return (
        f"#define N {n};\n"
        "Phil(i) = get.i.i -> get.i.(i+1)%N -> eat.i -> put.i.(i+1)%N -> put.i.i -> Phil(i);\n"
        "Fork(x) = get.x.x -> put.x.x -> Fork(x) [] get.(x-1+N)%N.x -> put.(x-1+N)%N.x -> Fork(x);\n"
        + last
        + "#assert College() deadlockfree;\n"
    )


def _measure(kind: str, arg: str, compiled: bool | None) -> dict:
    """One check in this (fresh) interpreter: its figures and the memory it grew by."""
    import psutil

    from gravitas_smt.csp import load_model

    proc = psutil.Process()
    rss0 = proc.memory_info().rss
    if kind == "dining":
        n, free = int(arg[:-1]), arg[-1] == "f"
        model = parse_model(dining(n, free))
    else:
        model = load_model(GRIDS[arg])
    t0, c0 = time.perf_counter(), time.process_time()
    r = check_assertion(model, model.assertions[0], compiled=compiled)
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    end = r.stats.extra.get("rss_bytes")  # the whole process, measured at the end of the search
    s = r.stats
    x = s.extra
    return {
        "verdict": r.verdict.value, "states": s.states, "transitions": s.transitions, "system": x.get("system"),
        "search": x["search_seconds"], "total": total, "cpu": cpu, "search_cpu": x.get("cpu_seconds"),
        "bytes_per_state": x.get("bytes_per_state"), "store_bytes_per_state": x.get("store_bytes_per_state"),
        "process_bytes_per_state": round((end - rss0) / s.states) if s.states and end else None,
        "peak_mib": round(s.peak_memory_bytes / 2**20),
    }


def _fresh(kind: str, arg: str, compiled: bool | None) -> dict:
    """:func:`_measure` in a new interpreter, so that no earlier run's freed memory hides this one's."""
    import json
    import subprocess

    mode = {None: "auto", False: "terms", True: "compiled"}[compiled]
    out = subprocess.run([sys.executable, __file__, "_one", kind, arg, mode], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _row(title: str, ds: list[dict]) -> str:
    """One line of figures over repeated runs: median and worst (lowest states/s, most bytes/state)."""
    import statistics

    d = ds[0]

    def fig(f, worst) -> str:
        xs = [f(x) for x in ds]
        xs = [x for x in xs if x is not None]
        if not xs:
            return "n/a"
        med = statistics.median(xs)
        return f"{med:.0f}" if len(xs) == 1 else f"{med:.0f} (worst {worst(xs):.0f})"

    return (
        f"{title} {d['verdict']:9} states={d['states']:>8} transitions={d['transitions']:>8} "
        f"runs={len(ds)} states/s (search cpu) {fig(lambda x: x['states'] / x['search_cpu'], min)} "
        f"(whole check cpu) {fig(lambda x: x['states'] / x['cpu'], min)}  bytes/state: "
        f"store {fig(lambda x: x['store_bytes_per_state'], max)} search RSS {fig(lambda x: x['bytes_per_state'], max)} "
        f"process RSS {fig(lambda x: x['process_bytes_per_state'], max)}  peak "
        f"{fig(lambda x: x['peak_mib'], max)} MiB"
    )


def run(n: int, free: bool, compiled: bool | None, repeat: int = 1) -> None:
    ds = [_fresh("dining", f"{n}{'f' if free else 'c'}", compiled) for _ in range(repeat)]
    kind = "compiled TS" if compiled is None else "process terms"
    print(_row(f"N={n} {'deadlock-free' if free else 'classic':13} {kind:13} ({ds[0]['system']:8})", ds), flush=True)


_CORPUS = Path(__file__).resolve().parents[2] / "shared/corpus/pat"
#: the corpus's grid-world models (first assertion of each): 8x8 worlds, guards and updates over a 64-cell array
GRIDS = {
    "return_home": _CORPUS / "thiago-amaral+3806ict-assignment/pat/return_home.csp",
    "jfernando02 explore": _CORPUS / "jfernando02+3806ict_assignment_3/pat/explore.csp",
    "GamerNato Part2": _CORPUS / "GamerNato+2022-3806ICT-Group-Assignment/Code/Part2.csp",
}


def grid(repeat: int = 1) -> None:
    """The corpus's grid-world models, return_home.csp beside PAT's throughput on it."""
    for name, path in GRIDS.items():
        if not path.exists():
            continue
        ds = [_fresh("grid", name, None) for _ in range(repeat)]
        pat = " (PAT: 20201 states, 39345 transitions, 1.378 s: 14660 states/s)" if name == "return_home" else ""
        print(_row(f"grid {name:18}", ds) + pat, flush=True)


def _cpu(fn):
    c0 = time.process_time()
    out = fn()
    return out, time.process_time() - c0


CELLS = ((2, 10, 5.0), (2, 12, 30.0), (1, 16, 5.0))


def plan_targets(seeds: int = 5, cells=CELLS, limit: float = 120.0, orders=("bfs", "bnb")) -> None:
    """The planning targets: the explicit engine (breadth first with dominance, and branch and bound)
    beside the DP oracle, median and worst over seeds; an order is dropped from a cell after a run over ``limit``."""
    import statistics
    from pathlib import Path

    from gravitas_smt.mission import generate_mission
    from gravitas_smt.planning import plan
    from gravitas_smt.ts import gains as gains_module

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from oracle import oracle

    for level, areas, target in cells:
        ours: dict[str, list[float]] = {o: [] for o in orders}
        ratios: dict[str, list[float]] = {o: [] for o in orders}
        theirs: list[float] = []
        live = list(orders)
        for seed in range(seeds):
            m = generate_mission(areas, seed)
            o, oc = _cpu(lambda m=m, lv=level: oracle(m, lv, "dp"))
            theirs.append(oc)
            for order in list(live):
                gains_module.ROUTE = order != "knap"  # knap: branch and bound without the route relaxation
                try:
                    r, c = _cpu(lambda m=m, lv=level, b=(order != "bfs"): plan(m, lv, "explicit", branch_and_bound=b))
                finally:
                    gains_module.ROUTE = True
                if r.status.value != "optimal" or r.lambda_ != o[1]:
                    raise SystemExit(f"L{level}/{areas} seed {seed} {order}: explicit {r.status.value} {r.lambda_}, "
                                     f"oracle {o[1]}")
                x = r.stats.extra
                cut = (x.get("bound_pruned_states") or 0) + (x.get("bound_pruned_frontier") or 0)
                mark = "*" if order == "bnb" else " "  # the default
                print(f"L{level} areas={areas} seed={seed} {order:4}{mark} {c:7.2f}s states={r.stats.states:>8} "
                      f"dominated={x.get('dominated_states')} retired={x.get('retired_states')} bound-cut={cut} "
                      f"dive={x.get('dive_value')} oracle {oc:7.2f}s ratio {c / oc if oc else 0:5.2f} "
                      f"lambda={r.lambda_}", flush=True)
                ours[order].append(c)
                ratios[order].append(c / oc if oc else float("inf"))
                if c > limit:
                    print(f"  (dropping {order} from this cell: {c:.0f} s > {limit:.0f} s)")
                    live.remove(order)
        for order in orders:
            t = ours[order]
            if not t:
                continue
            name = f"{order} (the default)" if order == "bnb" else order
            print(f"L{level} areas={areas} {name}: explicit median {statistics.median(t):.2f}s worst {max(t):.2f}s "
                  f"over {len(t)} seeds (target {target:.0f} s: "
                  f"{'met' if max(t) <= target and len(t) >= 5 else 'NOT met'});"
                  f" oracle median {statistics.median(theirs):.2f}s worst {max(theirs):.2f}s; ratio median "
                  f"{statistics.median(ratios[order]):.2f} worst {max(ratios[order]):.2f} (target 5)", flush=True)


def pipeline_family(segments: int = 10) -> None:
    """``gravitas check`` of the pipeline family's CSP# (seed 0), with and without dominance."""
    import resource
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = subprocess.run([sys.executable, str(root / "examples/gtn/pipeline.py"), str(segments), "0", "--csp"],
                          capture_output=True, text=True, check=True).stdout
    from gravitas_smt.explicit.store import Limits

    model = parse_model(text)
    for dominance in (True, False):  # the full search stops at 300,000 states (it needs millions)
        lim = None if dominance else Limits(max_states=300_000)
        r, c = _cpu(lambda d=dominance, lim=lim: check_assertion(model, model.assertions[0], dominance=d, limits=lim))
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        x = r.stats.extra
        print(f"pipeline segments={segments} dominance={dominance}: {r.verdict.value} value={r.value} "
              f"states={r.stats.states} cpu={c:.2f}s peak={peak:.0f}MiB dropped={x.get('dominated_states')} "
              f"reason={r.reason}", flush=True)


def chain_text(n: int, reach: bool = False) -> str:
    """The chain of pairwise incomparable states (``compare`` cells ``chain:N``, ``chain-reach:N``)."""
    query = f"reaches (L >= {3 * n})" if reach else "reaches (x >= 0) with max(L)"
    return (f"var n = 0; var x = 0; var L = 0;\nP() = [n < {n}] a{{n = n + 1; x = x + 2; L += 1;}} -> P();\n"
            f"#assert P() {query};\n")


def front_text(n: int, d: int) -> str:
    """The ``compare`` cells ``front3:N``, ``front4:N``: ``d - 1`` trading moves, ``d`` resources ``n, a, b(, c)``."""
    rs = "abc"[:d - 1]
    moves = " [] ".join(f"[n < {n}] m{k}{{n = n + 1; {rs[k]} = {rs[k]} + 2; {rs[k - 1]} = {rs[k - 1]} - 1;}} -> P()"
                        for k in range(d - 1))
    goal = " && ".join(f"{r} >= {-2 * n}" for r in rs)
    return ("var n = 0; " + " ".join(f"var {r} = 0;" for r in rs) + f"\nP() = {moves};\n"
            f"#assert P() reaches ({goal}) with max(a);\n")


def cell(spec: str) -> dict:
    """One ``compare`` cell in this interpreter: CPU seconds of the check and its answer."""
    import subprocess

    kind, *args = spec.split(":")
    nums = [int(a) for a in args]
    bnb = False if kind.endswith("-bfs") else None
    if kind.startswith("survey"):
        from gravitas_smt.mission import generate_mission
        from gravitas_smt.planning import plan

        level, areas, seed = nums
        m = generate_mission(areas, seed)
        r, c = _cpu(lambda: plan(m, level, "explicit", branch_and_bound=bnb is None))
        return {"cpu": c, "answer": [r.status.value, r.lambda_, r.stats.states]}
    dominance = True
    if kind.startswith("chain"):
        text = chain_text(nums[0], kind == "chain-reach")
        bnb = False
    elif kind in ("front3", "front4"):
        text = front_text(nums[0], int(kind[-1]))
        bnb = False
    elif kind == "counter":
        text = (f"var n = 0; var x = 0;\nP() = [n < {nums[0]}] a{{n = n + 1; x = x + 2;}} -> P();\n"
                "#assert P() reaches (n >= 0) with max(x);\n")
        bnb, dominance = False, False
    elif kind.startswith("pipeline"):
        root = Path(__file__).resolve().parents[1]
        text = subprocess.run([sys.executable, str(root / "examples/gtn/pipeline.py"), str(nums[0]), str(nums[1]),
                               "--csp"], capture_output=True, text=True, check=True).stdout
    else:
        raise ValueError(f"unknown cell {spec!r}")
    model = parse_model(text)
    r, c = _cpu(lambda: check_assertion(model, model.assertions[0], branch_and_bound=bnb, dominance=dominance))
    return {"cpu": c, "answer": [r.verdict.value, r.value, r.stats.states]}


def _cells(specs: list[str]) -> list[str]:
    """The cells, ``A-B`` in the last field spelled out."""
    out = []
    for spec in specs:
        head, _, last = spec.rpartition(":")
        if "-" in last:
            lo, hi = (int(x) for x in last.split("-"))
            out += [f"{head}:{k}" for k in range(lo, hi + 1)]
        else:
            out.append(spec)
    return out


def compare(argv: list[str]) -> None:
    """``compare --base DIR [--runs K] [--interleave] CELL ...`` (module docstring)."""
    import json
    import os
    import statistics
    import subprocess

    if "--base" not in argv:
        raise ValueError("compare needs --base DIR")
    k = argv.index("--base")
    base = str(Path(argv[k + 1]).resolve())
    argv = argv[:k] + argv[k + 2:]
    runs = 3
    if "--runs" in argv:
        k = argv.index("--runs")
        runs = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    interleave = "--interleave" in argv
    specs = _cells([a for a in argv if a != "--interleave"])
    here = str(Path(__file__).resolve().parents[1])
    trees = (("new", here), ("old", base))

    def one(tree: str, spec: str) -> dict:
        env = {**os.environ, "PYTHONPATH": tree}
        out = subprocess.run(["nice", sys.executable, __file__, "_cell", spec], capture_output=True, text=True,
                             env=env, check=True).stdout
        return json.loads(out.strip().splitlines()[-1])

    families: dict[str, list[tuple[float, float, float]]] = {}
    for spec in specs:
        got: dict[str, list[dict]] = {"new": [], "old": []}
        order = [t for _ in range(runs) for t in trees] if interleave else [t for t in trees for _ in range(runs)]
        for name, tree in order:
            got[name].append(one(tree, spec))
        answers = {json.dumps(d["answer"]) for ds in got.values() for d in ds}
        if len(answers) != 1:
            raise SystemExit(f"{spec}: the answers differ: {got}")
        new, old = ([d["cpu"] for d in got[n]] for n in ("new", "old"))
        ratios = [a / b if b else float("inf") for a, b in zip(new, old, strict=True)]
        med = statistics.median
        print(f"{spec:22} new {med(new):8.2f}s (worst {max(new):8.2f})  old {med(old):8.2f}s (worst {max(old):8.2f})"
              f"  new/old {med(ratios):6.3f} (worst {max(ratios):6.3f})  answer {got['new'][0]['answer']}",
              flush=True)
        families.setdefault(spec.rsplit(":", 1)[0] if spec.startswith(("survey", "pipeline")) else spec, []).append(
            (med(new), med(old), med(ratios)))
    for fam, rows in families.items():
        if len(rows) > 1:
            cols = list(zip(*rows, strict=True))
            print(f"{fam:22} over {len(rows)} cells: new median {statistics.median(cols[0]):.2f}s worst "
                  f"{max(cols[0]):.2f}s; old median {statistics.median(cols[1]):.2f}s worst {max(cols[1]):.2f}s; "
                  f"new/old median {statistics.median(cols[2]):.3f} worst {max(cols[2]):.3f}", flush=True)


def main(argv: list[str]) -> None:
    if argv[:1] == ["_cell"]:  # _cell SPEC: one compare cell, as JSON
        import json

        print(json.dumps(cell(argv[1])))
        return
    if argv[:1] == ["compare"]:
        compare(argv[1:])
        return
    if argv[:1] == ["_one"]:  # _one KIND ARG auto|terms|compiled: one measurement, as JSON (see _fresh)
        import json

        print(json.dumps(_measure(argv[1], argv[2], {"auto": None, "terms": False, "compiled": True}[argv[3]])))
        return
    if argv[:1] == ["plan"]:  # plan [SEEDS [LEVEL:AREAS ...]] [--only bfs|knap|bnb[,...]]
        orders: tuple[str, ...] = ("bfs", "bnb")
        if "--only" in argv:
            k = argv.index("--only")
            orders = tuple(argv[k + 1].split(","))
            if set(orders) - {"bfs", "knap", "bnb"}:
                raise ValueError(f"unknown order in {argv[k + 1]}")
            argv = argv[:k] + argv[k + 2:]
        chosen = [tuple(int(x) for x in c.split(":")) for c in argv[2:]]
        cells = [c for c in CELLS if not chosen or c[:2] in chosen]
        plan_targets(int(argv[1]) if len(argv) > 1 else 5, cells, orders=orders)
        return
    if argv[:1] == ["pipeline"]:
        pipeline_family(int(argv[1]) if len(argv) > 1 else 10)
        return
    repeat = 1
    if "--repeat" in argv:  # --repeat K: K fresh runs of each, median and worst
        k = argv.index("--repeat")
        repeat = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    for n in [int(a) for a in argv] or [6]:
        for free in (True, False):
            for compiled in (None, False):
                run(n, free, compiled, repeat)
    grid(repeat)


if __name__ == "__main__":
    if {"-h", "--help"} & set(sys.argv[1:]):
        print(__doc__)
        sys.exit(0)
    try:
        main(sys.argv[1:])
    except (ValueError, IndexError, KeyError) as e:  # a malformed argument list: say so, not a traceback
        print(f"bench_explicit.py: bad arguments {sys.argv[1:]} ({e!r}); see --help", file=sys.stderr)
        sys.exit(2)
