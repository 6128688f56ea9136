"""Benchmark of the explicit engine: states per second on the dining philosophers.

Run: ``python experiments/bench_explicit.py [N ...]`` (default N = 6). For each N
it checks ``deadlockfree`` on the deadlock-free variant (the last philosopher
picks the right fork first), which explores every reachable state, once on
the compiled transition system and once on process terms, and prints states,
transitions, seconds (wall clock of the search, of the whole check, and CPU
time of the whole check: on a shared machine the CPU figure is the stable
one), states/second, bytes/state and peak memory. It also
checks the classic variant, whose deadlock a breadth-first search finds
after a part of the space. A benchmark, not a test: figures vary with the load.
"""

from __future__ import annotations

import sys
import time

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


def run(n: int, free: bool, compiled: bool | None) -> None:
    model = parse_model(dining(n, free))
    t0, c0 = time.perf_counter(), time.process_time()
    r = check_assertion(model, model.assertions[0], compiled=compiled)
    total, cpu = time.perf_counter() - t0, time.process_time() - c0
    s = r.stats
    d = s.as_dict()
    search = d["search_seconds"]
    kind = "compiled TS" if compiled is None else "process terms"
    print(
        f"N={n} {'deadlock-free' if free else 'classic':13} {kind:13} {r.verdict.value:9} "
        f"states={s.states:>8} transitions={s.transitions:>8} search={search:7.3f}s total={total:7.3f}s "
        f"cpu={cpu:7.3f}s states/s: search {s.states / search if search else 0:>7.0f} "
        f"whole check (cpu) {s.states / cpu if cpu else 0:>7.0f}  bytes/state={d.get('bytes_per_state')} "
        f"peak={s.peak_memory_bytes / 2**20:.0f}MiB"
    )


def grid() -> None:
    """The corpus's 8x8 grid-planning model (thiago-amaral return_home.csp), where guards and
    updates over a 64-cell array dominate: the compiled closures' hot loop."""
    from pathlib import Path

    from gravitas_smt.csp import load_model

    path = Path(__file__).resolve().parents[2] / "shared/corpus/pat/thiago-amaral+3806ict-assignment/pat/return_home.csp"
    if not path.exists():
        return
    model = load_model(path)
    c0 = time.process_time()
    r = check_assertion(model, model.assertions[0])
    cpu = time.process_time() - c0
    s = r.stats
    search = s.extra["search_seconds"]
    print(
        f"grid return_home.csp {r.verdict.value} states={s.states} transitions={s.transitions} "
        f"search={search:.3f}s states/s: search {s.states / search:.0f} whole check (cpu) {s.states / cpu:.0f} "
        f"bytes/state={s.extra['bytes_per_state']} (PAT: 20201 states, 39345 transitions, 1.378 s)"
    )


def main(argv: list[str]) -> None:
    for n in [int(a) for a in argv] or [6]:
        for free in (True, False):
            for compiled in (None, False):
                run(n, free, compiled)
    grid()


if __name__ == "__main__":
    main(sys.argv[1:])
