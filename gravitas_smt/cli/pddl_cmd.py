"""``gravitas plan DOMAIN.pddl PROBLEM.pddl [--engine explicit|smt]``: PDDL through unified-planning.

The files are read by the framework's ``PDDLReader`` and answered by the
``gravitas`` engine (:mod:`gravitas_smt.up`); the plan, replayed on the
project's transition system by the engine, is printed as PDDL actions and
validated again by the framework's own plan validator. Its ``status`` has the words of every plan report
(:data:`STATUS`: ``optimal`` only when proven, ``feasible``, ``infeasible``, ``unknown``). Exit 0 a validated
plan, 1 none (unsolvable, or undecided within the limits), 2 bad input
(unreadable PDDL, a problem outside the engine's kind, or unified-planning
not installed: "install the [up] extra").
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import InternalError, OptionError, UnsupportedError
from ..io import atomic_write

ENGINES = ("explicit", "smt")

#: the engine's outcome -> the report's ``status``, the words of every ``gravitas plan`` report (survey missions,
#: GTNs: ``../shared/spec/survey-mission.md``); the framework's own statuses stay the UP engine's
STATUS = {"optimal": "optimal", "satisficing": "feasible", "unsolvable": "infeasible", "incomplete": "unknown",
          "timeout": "unknown"}

#: ``plan``'s flags for survey missions and GTNs -> whether the user gave it
_UNUSED = {
    "--level": lambda a: a.level is not None,
    "--horizon": lambda a: a.horizon is not None,
    "--reference": lambda a: a.reference is not None,
    "--no-warm-start": lambda a: a.no_warm_start,
    "--no-dominance": lambda a: a.no_dominance,
    "--no-certificate": lambda a: a.no_certificate,
    "--[no-]branch-and-bound": lambda a: a.branch_and_bound is not None,
}


def is_pddl(args: argparse.Namespace) -> bool:
    """True when ``plan`` was given a domain and a problem file (two .pddl arguments)."""
    problem = getattr(args, "problem", None)
    return problem is not None or str(args.mission).lower().endswith(".pddl")


def plan_pddl(args: argparse.Namespace) -> int:
    from ..up import require

    if args.problem is None:
        raise OptionError("a PDDL plan needs two files: gravitas plan DOMAIN.pddl PROBLEM.pddl")
    if args.engine not in ENGINES:
        raise OptionError(f"PDDL problems are answered by {' or '.join(ENGINES)}, not {args.engine!r}")
    from .limits import seconds

    timeout = seconds("--timeout", args.timeout)
    for flag, given in _UNUSED.items():  # an option of missions or GTNs is refused, not silently dropped
        if given(args):
            raise OptionError(f"{flag}: not an option for PDDL problems (survey missions or GTNs only)")
    require()
    from unified_planning.environment import get_environment
    from unified_planning.exceptions import UPNoSuitableEngineAvailableException
    from unified_planning.shortcuts import PlanValidator

    from ..up.compile import compile_problem
    from ..up.engine import GravitasEngine, to_plan
    from ..up.pddl import integer_problem, pddl_action, plan_for, read_pddl

    get_environment().credits_stream = None
    original = read_pddl(args.mission, args.problem)
    problem = integer_problem(original)
    if not GravitasEngine.supports(problem.kind):
        raise UnsupportedError(f"PDDL features outside the gravitas engine: {GravitasEngine.outside(problem.kind)}")
    compiled = compile_problem(problem)
    out = GravitasEngine(engine=args.engine).solve_compiled(compiled, timeout)
    report = {"domain": args.mission, "problem": args.problem, "engine": out.engine, "status": STATUS[out.status],
              "metric": compiled.metric, "value": out.value, "reason": out.reason, "plan": None,
              "proof": out.proof, "seconds": round(out.seconds, 6), "states": out.states, "horizon": out.horizon}
    if out.trace is not None:
        plan = to_plan(compiled, out.trace)
        mine = plan_for(original, plan)
        try:
            with PlanValidator(problem_kind=original.kind, plan_kind=mine.kind) as v:
                checked = v.validate(original, mine)
            on = "the problem as read"
        except UPNoSuitableEngineAvailableException:  # e.g. undefined numeric values: the retyped problem
            with PlanValidator(problem_kind=problem.kind, plan_kind=plan.kind) as v:
                checked = v.validate(problem, plan)
            on = "the retyped integer problem"
        if checked.status.name != "VALID":
            raise InternalError(f"the framework's validator rejects the plan: {checked.reason}")
        report.update(plan=[pddl_action(a) for a in mine.actions], replayed=True,
                      validated=f"{checked.engine_name} on {on}: {checked.status.name}")
    text = json.dumps(report, indent=2) + "\n"
    if args.out:
        atomic_write(args.out, text)
    sys.stdout.write(text if args.format == "json" else _text(report))
    return 0 if out.trace is not None else 1


def _text(r: dict) -> str:
    lines = [f"{r['problem']} ({r['domain']}), engine {r['engine']}: {r['status']}"]
    if r["reason"]:
        lines.append(f"  ({r['reason']})")
    if r["plan"] is not None:
        lines.append("plan:")
        lines += [f"  {a}" for a in r["plan"]] or ["  (empty)"]
        if r["metric"] is not None:
            lines.append(f"{r['metric']}: {r['value']}")
        lines.append("replayed on the transition system: ok")
        lines.append(f"validated by {r['validated']}")
    if r["proof"]:
        lines.append(f"proof: {r['proof']}")
    if r["states"] is not None:
        lines.append(f"states: {r['states']}")
    if r["horizon"] is not None:
        lines.append(f"horizon: {r['horizon']}")
    lines.append(f"time: {r['seconds']:.3f} s")
    return "\n".join(lines) + "\n"
