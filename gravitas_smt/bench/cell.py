"""The child side of a fresh-process measurement (see :mod:`gravitas_smt.bench.measure`).

``python -m gravitas_smt.bench.cell '{"mission": PATH, "level": L, "engine": E, "timeout": S}'``
plans once (``E`` an engine, ``oracle``, ``cpsat`` (the benchmarks' CP-SAT peer), or a name
in :data:`VARIANTS`) and
prints one JSON line: the answer (already validated by replay inside
:func:`gravitas_smt.planning.plan`), the CPU seconds of the planning call, the
CPU seconds of the whole process and its peak resident set.
"""

from __future__ import annotations

import json
import resource
import sys
import time

#: benchmark names for an engine run with options: the variants the measurements compare
VARIANTS: dict[str, tuple[str, dict]] = {
    "smt-cold": ("smt", {"warm_start": False}),  # without the heuristic's incumbent
    # the mission's GTN through the task-level encodings with the generic analysis alone
    "gtn-smt-bare": ("gtn-smt", {"providers": False}),
    "labels-nochild": ("labels", {"child": False}),  # without the child bound of large searches
    # the survey smt's levers (docs/decisions/2026-12-17-survey-smt-targets.md): the heuristic's start
    # alone and no walk bound (the search of 2026-12-13 on the text encoding); the walk bound's root alone
    "smt-heur": ("smt", {"labels_start": False, "walk": False}),
    "smt-root": ("smt", {"walk_depth": 0}),
    "smt-noquick": ("smt", {"quick": 0.0}),  # QF_LIA from the start, no plain-solver stage
    # the default's walk-bound prefix tree checked by Z3 off: the search of 2026-12-17 09:44
    # (docs/decisions/2026-12-17-survey-smt-3x.md)
    "smt-nosplit": ("smt", {"split": False}),
    # the split path before the LP in its tree (a 200 000-label start, one breadth-first tree that keeps the
    # start's plan): the default of 2026-12-17 13:19 (docs/decisions/2026-12-17-survey-smt-lp-tree.md)
    "smt-nolp": ("smt", {"tree_lp": False}),
    # the LP tree before the fixed costs were cut and the incumbent kicked
    # (docs/decisions/2026-12-17-survey-smt-margin.md): the default of 2026-12-17 15:41
    "smt-lptree": ("smt", {"lean": False}),
    "labels-nolp": ("labels", {"lp": False}),  # without the LP bound of the walk stage's last round
    # docs/decisions/2026-12-17-labels-warm-lp.md: the LP of the root alone in the walk stage's last round (the
    # search of 2026-12-17 10:00 on HiGHS through highspy); node LPs to depth 6, and to 8 with half the budget left
    "labels-rootlp": ("labels", {"node_depth": 0}),
    "labels-d6": ("labels", {"node_depth": 6, "node_energy": 0.0}),
    "labels-d8e5": ("labels", {"node_depth": 8, "node_energy": 0.5}),
    # docs/decisions/2026-12-17-labels-node-cost.md: node LPs to depth 4 only, no trials (the search of 2026-12-17
    # 14:35, with this round's cheaper node LPs)
    "labels-d4": ("labels", {"node_depth": 4}),
}


def _load_checkout_module(name: str, relative: str):
    """A module of the source checkout that is not installed (the test oracle, the benchmark peers)."""
    import importlib.util
    from pathlib import Path

    from ..errors import OptionError

    path = Path(__file__).resolve().parents[2] / relative
    if not path.exists():
        raise OptionError(f"{name} lives in the source checkout ({path}); it is not installed")
    spec = importlib.util.spec_from_file_location(name, path)
    module = sys.modules[name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _replayed(mission, level: int, who: str, plan) -> None:
    from ..errors import InternalError
    from ..mission.validate import validate

    if plan is not None and not validate(mission, level, plan).ok:
        raise InternalError(f"the {who}'s plan does not replay on the model")


def _oracle(mission, level: int):
    """The exact oracle of the test suite (``tests/oracle.py``), its plan replayed on the model."""
    status, value, plan = _load_checkout_module("gravitas_oracle", "tests/oracle.py").oracle(mission, level)
    _replayed(mission, level, "oracle", plan)
    return status, value, plan


def _cpsat(mission, level: int, timeout: float | None):
    """The CP-SAT peer (``experiments/peers/cpsat_survey.py``), its plan replayed on the model."""
    answer = _load_checkout_module("cpsat_survey", "experiments/peers/cpsat_survey.py").solve_cpsat(
        mission, level, timeout=timeout
    )
    _replayed(mission, level, "CP-SAT peer", answer.plan)
    return answer


def run(job: dict) -> dict:
    from ..mission import load_mission
    from ..mission.plan import plan_to_json
    from ..planning import plan

    mission = load_mission(job["mission"])
    level = int(job["level"])
    t0 = time.process_time()
    extra = {}
    if job["engine"] == "oracle":
        status, value, steps = _oracle(mission, level)
    elif job["engine"] == "cpsat":
        answer = _cpsat(mission, level, job.get("timeout"))
        status, value, steps = answer.status, answer.lambda_, answer.plan
        extra["solver_seconds"] = round(answer.solver_seconds, 4)
    else:
        engine, options = VARIANTS.get(job["engine"], (job["engine"], {}))
        result = plan(mission, level, engine=engine, timeout=job.get("timeout"), **options)
        status, value, steps = result.status.value, result.lambda_, result.plan
        if result.stats is not None and "engine_cpu_seconds" in result.stats.extra:
            extra["engine_seconds"] = result.stats.extra["engine_cpu_seconds"]  # without the replay
    # an engine may solve in a child process (RC2 under a time limit): its CPU and memory count too
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = time.process_time() - t0 + children.ru_utime + children.ru_stime
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {
        "status": status,
        "lambda": value,
        "plan": plan_to_json(steps) if steps is not None else [],
        "cpu_seconds": round(cpu, 4),
        "process_cpu_seconds": round(usage.ru_utime + usage.ru_stime + children.ru_utime + children.ru_stime, 4),
        "peak_rss_mb": round(max(usage.ru_maxrss, children.ru_maxrss) / 1024, 1),  # Linux reports KiB
        **extra,
    }


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    print(json.dumps(run(json.loads(args[0]))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
