"""A second bundled mission family, not a survey: a pipeline-inspection AUV, N segments.

Run it with ``python examples/gtn/pipeline.py [N [SEED]]`` (``--csp`` prints the CSP# model);
plan it with ``gravitas plan examples/gtn/pipeline.py:mission`` (the 4-segment instance of
seed 0) or ``gravitas plan 'examples/gtn/pipeline.py:pipeline(8, 0)'`` (any size and seed), or
from Python with ``pipeline(n, seed)``, which returns the GTN.

The family, as the test oracle (``tests/gtn/pipeline_oracle.py``) reads it. A pipeline runs
from the dock (position 0, at ``x[0] = 0``) through segment ends ``x[1] < … < x[N]``; segment
``k`` has length ``L[k]`` and reward ``R[k]``. The vehicle starts at the dock, surfaced.

- ``dive``: needs the vehicle surfaced and fewer than ``MAX_DIVES`` dives so far; submerges it
  (one more dive); energy ``DIVE_E``, time ``DIVE_T``.
- ``surface``: needs it submerged; surfaces it; energy ``SURF_E``, time ``SURF_T``.
- ``inspect(k)``: needs it submerged and segment ``k`` not yet inspected; travels from the
  current position ``p`` to ``k`` and inspects the segment: energy ``ie[p][k] = 2|x[p] - x[k]| +
  3 L[k]``, time ``it[p][k] = |x[p] - x[k]| + 2 L[k]``; reward ``R[k]``; the position becomes ``k``.
- ``dock``: once only, submerged; goes back to the dock and recharges: energy ``de[p] =
  2 x[p]`` for the way back (it must be affordable), time ``dt[p] = x[p] + DOCK_T``; afterwards
  the energy is ``E0`` (full) and the position 0.
- ``transmit``: once only, surfaced; sends the data: energy ``TX_E``, time ``TX_T``, reward
  ``TX_R``.
- ``recover``: surfaced; the support boat picks the vehicle up: time ``rt[p] = 2 + x[p] // 2``,
  reward ``REC_R``. Recovery is the critical goal.

Hierarchy: ``main`` is ``inspection; recover`` (ordered); ``inspection`` runs ``dive``,
``surface``, every ``inspect(k)``, ``dock`` and ``transmit`` any number of times in any order.
Resources: energy (``E0`` on launch, converted linearly, 1 per unit) and time (``T0``,
converted as ``⌊t^1.2⌋`` per execution's amount); every consumption needs the amount to be
left. Λ = rewards − Σ energy used − Σ ⌊time used by each execution^1.2⌋; the query is
``reaches recovered with max(Lambda)``.

Instances (``instance(n, seed)``): gaps ``x[k] - x[k-1]`` uniform in 2..6, lengths in 2..5,
rewards in 40..90; ``E0`` half of the energy of inspecting every segment in order from the
dock (at least enough for the first segment and the way back), ``T0`` 90% of the
time of inspecting every segment in order and recovering, plus one dive, surfacing,
transmission and dock stop.
"""

from __future__ import annotations

import random
import sys
from dataclasses import dataclass

from gravitas_smt.gtn import GTN, Conversion, Resource, make_gtn, make_task, to_csp
from gravitas_smt.lang.decl import VarDecl

MAX_DIVES = 2
DIVE_E, DIVE_T = 3, 2
SURF_E, SURF_T = 2, 2
DOCK_T = 5
TX_E, TX_T, TX_R = 2, 3, 40
REC_R = 100
#: the most segments :func:`instance` makes: its cost tables hold (n + 1)² entries (100,000 segments filled 2 GB
#: before any engine started, past a plan's --timeout, which starts after the target is loaded); the engines
#: prove 12, so this leaves room and refuses the mistyped size at once
MAX_SEGMENTS = 200
ENERGY_CONVERSION = Conversion("linear", (1.0,))
TIME_CONVERSION = Conversion.paper(1.0, 1.2)


@dataclass(frozen=True)
class PipelineInstance:
    """The numbers of one instance: segment ends ``x`` (``x[0] = 0``, the dock), lengths, rewards, budgets."""

    x: tuple[int, ...]
    length: tuple[int, ...]  # index 0 unused (0)
    reward: tuple[int, ...]  # index 0 unused (0)
    energy: int
    time: int

    @property
    def n(self) -> int:
        return len(self.x) - 1

    def ie(self, p: int, k: int) -> int:
        return 2 * abs(self.x[p] - self.x[k]) + 3 * self.length[k]

    def it(self, p: int, k: int) -> int:
        return abs(self.x[p] - self.x[k]) + 2 * self.length[k]

    def de(self, p: int) -> int:
        return 2 * self.x[p]

    def dt(self, p: int) -> int:
        return self.x[p] + DOCK_T

    def rt(self, p: int) -> int:
        return 2 + self.x[p] // 2


def instance(n: int, seed: int = 0) -> PipelineInstance:
    """A seeded random instance with ``n`` segments."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SEGMENTS:  # 'a', 4.0: no TypeError
        raise ValueError(f"a pipeline has 1 to {MAX_SEGMENTS} segments, got {n!r}")
    rng = random.Random(f"pipeline-{n}-{seed}")
    x = [0]
    for _ in range(n):
        x.append(x[-1] + rng.randint(2, 6))
    length = [0] + [rng.randint(2, 5) for _ in range(n)]
    reward = [0] + [rng.randint(40, 90) for _ in range(n)]
    inst = PipelineInstance(tuple(x), tuple(length), tuple(reward), 0, 0)
    full_e = sum(inst.ie(k - 1, k) for k in range(1, n + 1))
    single = inst.ie(0, 1) + inst.de(1)
    energy = max(full_e // 2, single) + DIVE_E + SURF_E + TX_E
    full_t = sum(inst.it(k - 1, k) for k in range(1, n + 1)) + inst.rt(n)
    time = (full_t * 9) // 10 + DIVE_T + SURF_T + TX_T + DOCK_T
    return PipelineInstance(tuple(x), tuple(length), tuple(reward), energy, time)


def pipeline_gtn(inst: PipelineInstance, name: str = "") -> GTN:
    """The GTN of ``inst`` (see the module docstring)."""
    n = inst.n
    pts = range(n + 1)
    ie = tuple(tuple(inst.ie(p, k) if k else 0 for k in pts) for p in pts)
    it = tuple(tuple(inst.it(p, k) if k else 0 for k in pts) for p in pts)
    tasks = [
        make_task(
            "dive",
            f"surfaced == 1 && dives < {MAX_DIVES}",
            "surfaced = 0; dives += 1;",
            consumes={"energy": DIVE_E, "time": DIVE_T},
        ),
        make_task(
            "surface", "surfaced == 0", "surfaced = 1;", consumes={"energy": SURF_E, "time": SURF_T}
        ),
    ]
    for k in range(1, n + 1):
        tasks.append(
            make_task(
                f"inspect({k})",
                f"surfaced == 0 && inspected[{k}] == 0",
                f"inspected[{k}] = 1; pos = {k};",
                consumes={"energy": f"ie[pos][{k}]", "time": f"it[pos][{k}]"},
                reward=inst.reward[k],
            )
        )
    tasks += [
        make_task(
            "dock",
            "surfaced == 0 && docked == 0",
            f"docked = 1; pos = 0; energy = {inst.energy};",
            consumes={"energy": "de[pos]", "time": "dt[pos]"},
        ),
        make_task(
            "transmit",
            "surfaced == 1 && sent == 0",
            "sent = 1;",
            consumes={"energy": TX_E, "time": TX_T},
            reward=TX_R,
        ),
        make_task(
            "recover", "surfaced == 1", "recovered = 1;", consumes={"time": "rt[pos]"}, reward=REC_R
        ),
        make_task(
            "inspection",
            subtasks=["dive", "surface", *(f"inspect({k})" for k in range(1, n + 1)), "dock",
                      "transmit"],
        ),
        make_task("main", subtasks=["inspection", "recover"], ordered=True),
    ]
    variables = [
        VarDecl("pos", (0,), lo=0, hi=n),
        VarDecl("inspected", (0,) * (n + 1), shape=(n + 1,), lo=0, hi=1),
        VarDecl("surfaced", (1,), lo=0, hi=1),
        VarDecl("dives", (0,), lo=0, hi=MAX_DIVES),
        VarDecl("docked", (0,), lo=0, hi=1),
        VarDecl("sent", (0,), lo=0, hi=1),
        VarDecl("recovered", (0,), lo=0, hi=1),
    ]
    return make_gtn(
        tasks,
        "main",
        variables,
        consts={
            "ie": ie,
            "it": it,
            "de": tuple(inst.de(p) for p in pts),
            "dt": tuple(inst.dt(p) for p in pts),
            "rt": tuple(inst.rt(p) for p in pts),
        },
        resources=[
            Resource("energy", inst.energy, ENERGY_CONVERSION),
            Resource("time", inst.time, TIME_CONVERSION),
        ],
        goals={"recovered_ok": "recovered == 1"},
        critical=["recovered_ok"],
        name=name or f"pipeline_{n}",
    )


def pipeline(n: int, seed: int = 0) -> GTN:
    """The GTN of the seeded instance with ``n`` segments.

    >>> g = pipeline(4, 0)
    >>> sorted(g.tasks)[:4], [r.name for r in g.resources]
    (['dive', 'dock', 'inspect(1)', 'inspect(2)'], ['energy', 'time'])
    """
    return pipeline_gtn(instance(n, seed), f"pipeline_{n}_s{seed}")


#: the 4-segment instance of seed 0, for ``gravitas plan examples/gtn/pipeline.py:mission``
mission = pipeline(4, 0)


def main(argv: list[str] | None = None) -> int:
    """``python examples/gtn/pipeline.py [N] [SEED] [--csp]``: a bad argument is a usage error (exit 2)."""
    import argparse

    ap = argparse.ArgumentParser(description="the pipeline-inspection GTN family: solve or print one instance")
    ap.add_argument("n", type=int, nargs="?", default=4, help=f"segments (1 to {MAX_SEGMENTS}; default 4)")
    ap.add_argument("seed", type=int, nargs="?", default=0, help="the instance's seed (default 0)")
    ap.add_argument("--csp", action="store_true", help="print the CSP# model instead of solving it")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        g = pipeline(args.n, args.seed)
    except ValueError as exc:
        ap.error(str(exc))
    if args.csp:
        sys.stdout.write(to_csp(g))
        return 0
    from gravitas_smt.explicit.check import check_assertion
    from gravitas_smt.gtn.pipeline import gtn_model_and_names

    model, names = gtn_model_and_names(g)
    r = check_assertion(model, model.assertions[0])
    tasks = names.tasks_of(r.witness) if r.witness else ()
    sys.stdout.write(f"{r.verdict.value}: Lambda = {r.value}, plan: {' '.join(tasks)}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
