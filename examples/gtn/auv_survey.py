"""The paper's AUV survey as a Goal Task Network, built from CSP# strings, planned two ways.

Run it with ``python examples/gtn/auv_survey.py`` (``--csp`` prints the CSP# model, which is
bundled as ``examples/gtn/auv_survey.csp``: ``gravitas check examples/gtn/auv_survey.csp``).

Tasks, as in the paper's Section 4: ``goto(i)`` moves the vehicle to position
``i`` (paying energy by a distance table), ``survey(i)`` is ``goto(i)`` followed
by the lawn-mowing of area ``i`` (paying energy, earning the area's reward,
at most once because of ``visited``), ``mission`` runs any surveys in any
order, ``rendezvous`` goes home for a reward, and ``main`` is ``mission;
rendezvous``. Energy converts into Λ by the paper's ``⌊r·consumed^e⌋``; being
home after the rendezvous is a critical goal.

The planning query ``reaches goal with max(Lambda)`` is answered by the
explicit engine on the CSP# text (the one pipeline every engine uses) and by
the GTN's own valid-execution semantics, and the two must agree.
"""

from __future__ import annotations

import sys

from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.gtn import GTN, Conversion, Resource, make_gtn, make_task, optimum, to_csp
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.lang.decl import VarDecl

#: distances between position 0 (home) and the three survey areas 1..3
DIST = ((0, 5, 10, 8), (5, 0, 6, 7), (10, 6, 0, 4), (8, 7, 4, 0))
#: energy of each area's internal survey and its reward (index 0 unused)
SURVEY = (0, 10, 15, 12)
REWARD = (0, 30, 50, 40)
ENERGY = 50
RENDEZVOUS = 100


def auv_gtn(energy: int = ENERGY, r: float = 1.0, e: float = 1.0) -> GTN:
    """The survey GTN with ``energy`` on launch and the conversion ``⌊r·consumed^e⌋``."""
    tasks = []
    for i in (1, 2, 3):
        tasks.append(
            make_task(
                f"goto({i})",
                f"visited[{i}] == 0",
                f"pos = {i};",
                consumes={"energy": f"dist[pos][{i}]"},
            )
        )
        tasks.append(
            make_task(
                f"survey({i})",
                effect=f"visited[{i}] = 1;",
                subtasks=[f"goto({i})"],
                ordered=True,
                consumes={"energy": SURVEY[i]},
                reward=REWARD[i],
            )
        )
    tasks += [
        make_task("goto(0)", "pos != 0", "pos = 0;", consumes={"energy": "dist[pos][0]"}),
        make_task("mission", subtasks=["survey(1)", "survey(2)", "survey(3)"]),
        make_task(
            "rendezvous", effect="home = 1;", subtasks=["goto(0)"], ordered=True, reward=RENDEZVOUS
        ),
        make_task("main", subtasks=["mission", "rendezvous"], ordered=True),
    ]
    variables = [
        VarDecl("pos", (0,), lo=0, hi=3),
        VarDecl("visited", (0, 0, 0, 0), shape=(4,), lo=0, hi=1),
        VarDecl("home", (0,), lo=0, hi=1),
    ]
    return make_gtn(
        tasks,
        "main",
        variables,
        consts={"dist": DIST},
        resources=[Resource("energy", energy, Conversion.paper(r, e))],
        goals={"back_home": "home == 1"},
        critical=["back_home"],
        name="auv_survey",
    )


def plan(g: GTN) -> tuple[int | None, tuple[str, ...], int | None]:
    """(explicit engine's optimum, its plan as task names, the direct semantics' optimum)."""
    model, names = gtn_model_and_names(g)
    result = check_assertion(model, model.assertions[0])
    direct = optimum(g)
    tasks = names.tasks_of(result.witness) if result.witness else ()
    return result.value, tasks, direct.value if direct else None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    g = auv_gtn()
    if "--csp" in argv:
        sys.stdout.write(to_csp(g))
        return 0
    value, tasks, direct = plan(g)
    sys.stdout.write(f"explicit engine: Lambda = {value}, plan: {' '.join(tasks)}\n")
    sys.stdout.write(f"GTN semantics:   Lambda = {direct}\n")
    return 0 if value == direct else 1


if __name__ == "__main__":
    raise SystemExit(main())
