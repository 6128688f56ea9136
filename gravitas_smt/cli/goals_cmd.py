"""``gravitas goals``: goal consistency, minimal conflicts, achievable subsets and goal selection.

``gravitas goals MODEL.csp --goals g1,g2,g3`` reasons about the named
``#define`` conditions (or inline conditions such as ``hvContact == 0``)
over a process of the model (``--process``, default the first assertion's);
``gravitas goals MISSION.json --level 2`` over the mission's areas and its
rendezvous (``--goals`` picks some; default all), with Λ and the energy left.

It prints whether the goals are jointly achievable (with the witness), a
minimal conflict by each ``--method`` with the checker calls it took, with
``--enumerate`` every minimal conflict (MUS), maximal achievable subset (MSS)
and minimal correction set (MCS), and the goal selection: the subset with the
largest Λ that keeps the critical goals, and the plan to it. Negative answers
say whether they are proven or only hold within ``--horizon`` steps. ``--horizon K``
counts steps of the model's large-block system on both engines: a step is one task
execution with the bookkeeping around it (``tau``, ``if``, ``;``, ``Skip``), and a
GTN takes one more step into its root task, so a plan of ``n`` task executions needs
``K = n + 1``; the smt horizon the report prints counts the same steps.
Exit code 0 when the goals are jointly achievable, 1 when they conflict. Under ``--method both``
the core method runs after ``minimise`` with ``--core-timeout`` seconds (default
:data:`CORE_TIMEOUT`): past it, it is reported as not decided and ``minimise`` answers.
``--timeout S`` bounds the whole command (loading the model, building the
problem and the checkers, every method, goal selection) through one
:func:`gravitas_smt.budget.limited`; ``--core-timeout`` inside it bounds the core
method alone, so the smaller of the two holds for the core. Past ``--timeout``
the report gives what was proven before the limit (the achievability answer if
decided, each method's conflict once verified minimal, the goal sets decided),
says what is therefore not proven, gives no goal set as chosen, and exits 1, as
``check`` does for an INCONCLUSIVE answer; JSON ``status`` is ``limit`` (else
``complete``) and ``limit`` the reason.
For a mission the default ``--method`` is ``minimise`` on the explicit engine:
building the Z3 unrolling of a mission's event-level system takes seconds a
step, so ``--method core|both`` there is for small missions.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import InputFileError, OptionError, TimeLimitError

#: the core method's default time under ``--method both``: its unsat answers are bounded model checking
#: proofs, which took 70 s on 6 pipeline segments where minimise answered in 2 s (issue 12, item 5; about
#: 2 s since the goals' slice and the finite-domain solver, docs/decisions/2026-12-17-goals-horizon-core.md)
CORE_TIMEOUT = 10.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("goals", help="goal consistency, minimal conflicts and goal selection")
    p.add_argument("model", help="a .csp model, a gravitas-survey/1 mission .json, or a GTN "
                                 "(FILE.py[:NAME], MODULE:NAME, a gravitas-gtn/1 .json or .toml)")
    p.add_argument("--goals",
                   help="comma-separated goals: #define names or conditions (missions: area names, rendezvous)")
    p.add_argument("--process", help="the process to reason about (CSP#; default the first assertion's)")
    p.add_argument("--reward", action="append", default=[], metavar="GOAL=N", help="a goal's reward in Λ (CSP#)")
    p.add_argument("--critical", default="",
                   help="comma-separated critical goals, added to --goals if not there "
                        "(CSP#; missions say it in the file)")
    p.add_argument("--objective", metavar="EXPR",
                   help="Λ as an expression of the model (CSP#; default: E of the process's "
                        "'reaches G with max(E)' assertion, else the goals' rewards)")
    p.add_argument("--method", choices=("core", "minimise", "both"),
                   help="unsat cores (smt), Algorithm 1, or both cross-checked (default: both; missions: minimise, "
                        "as the event-level Z3 unrolling of a mission is slow to build)")
    p.add_argument("--core-timeout", type=float, metavar="S",
                   help="seconds for the unsat-core method (default with --method both: "
                        f"{CORE_TIMEOUT:g}; past it the core is reported as not decided and minimise answers)")
    p.add_argument("--timeout", type=float, metavar="S",
                   help="stop after S seconds in all (the model's load, both methods, the checkers' build, goal "
                        "selection): what was proven before is printed, what was not is said, exit 1; "
                        "--core-timeout still bounds the core method inside it (the smaller wins)")
    p.add_argument("--engine", default="explicit", choices=("explicit", "smt"),
                   help="the oracle of Algorithm 1 and of goal selection (unsat cores always use smt)")
    p.add_argument("--enumerate", action="store_true", help="list every MUS, MSS and MCS (MARCO)")
    p.add_argument("--horizon", type=int, metavar="K",
                   help="bound executions to K steps of the model's large-block system, on both engines: one "
                        "step per task execution, its tau/if/;/Skip bookkeeping merged in (a GTN: n executions "
                        "need K = n + 1, one step into the root task); answers say 'within K steps'")
    p.add_argument("--level", type=int, choices=(1, 2), help="mission abstraction level (default 2; missions only)")
    p.add_argument("--format", default="text", choices=("text", "json"))
    from .csp_cmds import add_allow_import

    add_allow_import(p)
    from .progress import add_quiet

    add_quiet(p)
    p.set_defaults(func=run_goals)


def _problem(args: argparse.Namespace):
    """The problem ``args`` name, and for a GTN its CSP# names and resources (else None)."""
    from ..gtn.load import is_gtn_target
    from .limits import at_least

    at_least("--horizon", args.horizon, 0)
    if is_gtn_target(args.model):
        return _gtn_problem(args)
    return _csp_or_mission_problem(args), None


def _csp_or_mission_problem(args: argparse.Namespace):
    from ..goals.goal import split_goals
    from ..goals.manager import problem_of

    path = Path(args.model)
    try:
        is_file = path.is_file()
    except OSError as exc:  # e.g. a name longer than the file system allows
        raise InputFileError(args.model, f"cannot read: {exc.strerror or exc}") from None
    if not is_file:
        raise InputFileError(args.model, "no such file")
    goals = split_goals(args.goals) if args.goals else None
    if path.suffix.lower() == ".json":
        from .mission_cmds import load_survey

        if args.reward or args.critical or args.process or args.objective:
            raise OptionError(
                "--reward, --critical, --objective and --process are for CSP# models; a mission file says them"
            )
        return problem_of(load_survey(args.model), goals, level=2 if args.level is None else args.level)
    from ..csp import load_model

    if args.level is not None:
        raise OptionError("--level is an option for survey missions, not for a CSP# model")
    critical = split_goals(args.critical) if args.critical else ()
    if goals is None and not critical:
        raise OptionError("--goals (or --critical) is required for a CSP# model")
    return problem_of(
        load_model(path, allow_imports=args.allow_imports), goals or [], process=args.process,
        rewards=_rewards(args), critical=critical,
        objective=args.objective,
    )


def _gtn_problem(args: argparse.Namespace):
    """A GTN target (as ``gravitas plan`` takes it): its named goals, its critical goals, its Λ.

    ``--goals`` defaults to every goal the GTN names and ``--critical`` adds to the GTN's
    own; the objective is the GTN's (the ``max`` of its ``reaches goal`` assertion).
    Returns the problem and what the report needs to name tasks and resources.
    """
    from .. import budget
    from ..goals.goal import split_goals
    from ..goals.manager import problem_of
    from ..gtn.load import load_gtn
    from ..gtn.pipeline import gtn_model_and_names

    if args.process:
        raise OptionError("--process is for CSP# models; a GTN's process is its root task")
    if args.level is not None:
        raise OptionError("--level is an option for survey missions, not for a GTN")
    if args.allow_imports:
        raise OptionError("--allow-import is for CSP# models; a GTN's functions come with it")
    left = budget.remaining()  # a GTN's own Python code is stopped by a timer, not by the budget's ticks
    try:
        gtn = load_gtn(args.model, None if left is None else max(left, 1e-6))
    except TimeLimitError:  # the run's limit, named as the run's (the loader was given only what was left of it)
        budget.tick(f"loading the GTN {args.model} (its code was still running)", every=1)
        raise
    goals = split_goals(args.goals) if args.goals else list(gtn.goals)
    critical = list(dict.fromkeys([*gtn.critical, *(split_goals(args.critical) if args.critical else ())]))
    if not goals and not critical:
        raise OptionError(f"{args.model}: the GTN names no goals; give --goals (conditions or #define names)")
    model, names = gtn_model_and_names(gtn)
    problem = problem_of(model, goals, rewards=_rewards(args), critical=critical, objective=args.objective)
    return problem, (names, tuple(r.name for r in gtn.resources))


def _rewards(args: argparse.Namespace) -> dict[str, int]:
    rewards = {}
    for item in args.reward:
        name, eq, value = item.rpartition("=")
        if not eq or not name.strip():
            raise OptionError(f"--reward {item!r}: expected GOAL=N")
        try:
            rewards[name.strip()] = int(value)
        except ValueError:
            raise OptionError(f"--reward {item!r}: {value!r} is not an integer") from None
    return rewards


def run_goals(args: argparse.Namespace) -> int:
    from .. import budget
    from ..goals.manager import STOPPED, minimal_conflicts, select_goals
    from ..goals.select import Selection
    from ..result import Status
    from .limits import seconds
    from .progress import Progress, wanted

    method = args.method or "both"
    given = args.core_timeout is not None
    core_limit = seconds("--core-timeout", args.core_timeout)  # inf: no limit
    timeout = seconds("--timeout", args.timeout)  # inf: no limit; nan, 0, negative: exit 2
    if given and method == "minimise":
        raise OptionError("--core-timeout bounds the core method: use it with --method core or both")
    with budget.limited(timeout):  # the whole command: the model's load too
        try:
            problem, gtn = _problem(args)
        except budget.LimitReached as exc:
            return _not_built(args, exc.reason, timeout)
        except TimeLimitError as exc:
            return _not_built(args, exc.message.replace(": no plan", ""), timeout)
        method = args.method or ("minimise" if problem.resource is not None else "both")
        core_timeout = core_limit if given or method != "both" else CORE_TIMEOUT
        with Progress("gravitas goals", wanted(args)) as bar:
            # on the explicit engine the selection is a lookup in the search minimise needs too: first, so that
            # a time limit met later (the core method's proofs) still leaves the plan (the answers are the same)
            selection, limit = None, None
            if args.engine == "explicit":
                bar.set("goal selection")
                selection = select_goals(problem, engine=args.engine, horizon=args.horizon)
                limit = _stopped(selection, STOPPED)
            bar.set(f"minimal conflicts ({method})")
            report = minimal_conflicts(
                problem, method=method, engine=args.engine, horizon=args.horizon, enumerate=args.enumerate,
                core_timeout=core_timeout,
            )
            # the first limit met: the selection's when it ran first (the conflicts then had no time to start)
            limit = limit or report.limit
            if selection is None and limit is None:
                bar.set("goal selection")
                selection = select_goals(problem, engine=args.engine, horizon=args.horizon)
                limit = _stopped(selection, STOPPED)
            elif selection is None:
                selection = Selection(Status.UNKNOWN, reason=f"{STOPPED}not started")
    out = _as_dict(args.model, problem, report, selection, limit, timeout)
    if gtn is not None:
        _name_tasks(out, selection, *gtn)
    if args.format == "json":
        print(json.dumps(out, indent=2))
    else:
        print(_text(out))
    return 1 if limit is not None or not report.achievable else 0


def _stopped(selection, prefix: str) -> str | None:
    """Where the run's time limit stopped a selection (its reason after ``prefix``), None if it did not."""
    return selection.reason[len(prefix):] if (selection.reason or "").startswith(prefix) else None


def _not_built(args: argparse.Namespace, reason: str, timeout: float | None) -> int:
    """The time limit fell before the problem was built (the model loading, its system compiling): nothing
    decided, exit 1 (as ``check`` answers a model not loaded)."""
    if args.format == "json":  # the keys of every report that :func:`_as_dict` gives, nothing decided
        from ..goals.select import Selection
        from ..result import Status

        print(json.dumps({
            "status": "limit", "limit": f"{reason} (building the problem)", "timeout": timeout,
            "model": args.model, "process": None, "goals": [], "achievable": None, "witness": None,
            "qualifier": None, "horizon": None, "bound_reason": None, "conflicts": {}, "undecided": {},
            "engines": {}, "calls": {}, "selection": Selection(Status.UNKNOWN, reason="not started").as_dict(),
        }, indent=2))
    else:
        print(f"goals over {args.model}: nothing decided\n"
              f"time limit: {reason} (building the problem)\n"
              "  not proven: whether the goals are jointly achievable, any conflict, any goal selection")
    return 1


def _as_dict(target: str, problem, report, selection, limit: str | None = None, timeout=None) -> dict:
    """The report as JSON: ``model`` the target as given (the file, as ``check`` names it), ``process`` what
    the goals are reasoned over (a CSP# process, a GTN's root task, a mission at its level). ``status`` is
    ``complete``, or ``limit`` when ``--timeout`` stopped the command (``limit`` then says where, and
    ``decided`` lists each method's goal sets decided before it)."""
    sets = lambda xs: [sorted(x, key=problem.goals.names.index) for x in xs]  # noqa: E731
    out = {
        "status": "complete" if limit is None else "limit",
        "limit": limit,
        "timeout": timeout,
        "model": target,
        "process": problem.name,
        "goals": [
            {"name": g.name, "reward": g.reward, "critical": g.critical} for g in problem.goals
        ],
        "achievable": report.achievable,
        "witness": list(report.witness) if report.witness is not None else None,
        "qualifier": report.qualifier,
        "horizon": report.horizon,
        "bound_reason": report.bound_reason,
        "conflicts": {
            m: (sets([c])[0] if c is not None else None) for m, c in report.conflicts.items()
        },
        "undecided": report.undecided,
        "engines": report.engines,
        "calls": report.calls,
        "selection": selection.as_dict(),
    }
    if problem.resource is not None and selection.values:
        out["selection"][f"{problem.resource}_left"] = selection.values.get(problem.resource)
    if limit is not None:
        out["decided"] = {
            m: {"qualifier": report.qualifiers[m],
                "sets": [{"goals": sets([g])[0], "achievable": ok} for g, ok in answered]}
            for m, answered in report.decided.items()
        }
    if report.enumerations:
        out["enumeration"] = {
            m: {"muses": sets(e.muses), "msses": sets(e.msses), "mcses": sets(e.mcses), "calls": e.calls}
            for m, e in report.enumerations.items()
        }
    return out


def _name_tasks(out: dict, selection, names, resources: tuple[str, ...]) -> None:
    """A GTN's report: the witness and the plan as task names too, and each resource left."""
    if out["witness"] is not None:
        out["witness_tasks"] = list(names.tasks_of(tuple(out["witness"])))
    sel = out["selection"]
    if sel["plan"] is not None:
        sel["tasks"] = list(names.tasks_of(tuple(sel["plan"])))
        for r in resources:
            sel[f"{r}_left"] = selection.values.get(r)


def _text(out: dict) -> str:
    def show(xs) -> str:
        return "{" + ", ".join(xs) + "}"

    lines = [f"goals over {out['model']} ({out['process']}): {show(g['name'] for g in out['goals'])}"]
    if out["achievable"] is None:
        lines.append("jointly achievable: not decided (the time limit came first)")
    elif out["achievable"]:
        lines.append("jointly achievable: yes")
        lines.append(f"  witness: <init -> {' -> '.join(out['witness'])}>" if out["witness"] else "  witness: <init>")
        if out.get("witness_tasks") is not None:
            lines.append(f"  witness tasks: {', '.join(out['witness_tasks']) or '(none)'}")
    else:
        lines.append(f"jointly achievable: no ({out['qualifier']})")
    if out["bound_reason"]:
        lines.append(f"  smt horizon {out['horizon']}: {out['bound_reason']}")
    elif out["horizon"] is not None:
        k = out["horizon"]
        lines.append(f"  horizon {k} (no completeness bound: incompatible only within {k} steps)")
    for m in out["engines"]:
        c = out["conflicts"].get(m)
        what = out["undecided"][m] if m in out["undecided"] else show(c) if c is not None else "none"
        lines.append(f"minimal conflict ({m}, {out['engines'][m]}): {what}  [{out['calls'].get(m, 0)} checker calls]")
    for m, e in out.get("enumeration", {}).items():
        lines.append(f"enumeration (shrink by {m}): {e['calls']} checker calls")
        lines.append(f"  minimal conflicts (MUS):       {', '.join(map(show, e['muses'])) or 'none'}")
        lines.append(f"  maximal achievable (MSS):      {', '.join(map(show, e['msses'])) or 'none'}")
        lines.append(f"  minimal corrections (MCS):     {', '.join(map(show, e['mcses'])) or 'none'}")
    s = out["selection"]
    lines.append(f"selection: {s['status']}" + (f" ({s['reason']})" if s["reason"] else ""))
    if s["plan"] is not None:
        lines.append(f"  pursue: {show(s['chosen'])}   drop: {show(s['dropped'])}")
        lines.append(f"  Λ = {s['lambda']}")
        for key, value in s.items():
            if key.endswith("_left"):
                lines.append(f"  {key.replace('_', ' ')}: {value}")
        lines.append(f"  plan: <init -> {' -> '.join(s['plan'])}>" if s["plan"] else "  plan: <init>")
        if s.get("tasks") is not None:
            lines.append(f"  tasks: {', '.join(s['tasks']) or '(none)'}")
    if out["limit"] is not None:
        lines.extend(_limit_lines(out, show))
    return "\n".join(lines)


#: the goal sets decided before a time limit shown per method in the text (the JSON has them all)
SHOWN_SETS = 12


def _limit_lines(out: dict, show) -> list[str]:
    """What ``--timeout`` stopped: where, what is therefore not proven, the goal sets decided before it."""
    lines = [f"time limit: {out['limit']}"]
    missing = [] if out["achievable"] is not None else ["whether the goals are jointly achievable"]
    missing += [f"the {m} method's minimal conflict" for m in out["engines"] if m in out["undecided"]]
    from ..goals.manager import STOPPED

    if (out["selection"]["reason"] or "").startswith(STOPPED):
        missing.append("the goal selection (no goal set is chosen as the best)" if out["selection"]["plan"] is None
                       else "the selection's optimality (its plan is the best found before the limit)")
    lines.append(f"  not proven: {'; '.join(missing)}")
    for m, decided in out["decided"].items():
        sets = decided["sets"]
        lines.append(f"  goal sets decided before the limit ({m}, {out['engines'].get(m, 'smt')}): {len(sets)}")
        for d in sets[:SHOWN_SETS]:
            what = "achievable" if d["achievable"] else f"not achievable ({decided['qualifier']})"
            lines.append(f"    {show(d['goals'])}: {what}")
        if len(sets) > SHOWN_SETS:
            lines.append(f"    ... {len(sets) - SHOWN_SETS} more (--format json lists them all)")
    return lines
