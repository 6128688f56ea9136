"""``gravitas mission generate|to-csp``, ``gravitas plan`` and ``gravitas validate``.

Exit codes: 0 a plan was found (``optimal``/``feasible``) or validates;
1 infeasible, undecided (``unknown``) or a plan that does not validate;
2 bad input (a malformed mission or plan file names the field at fault).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable

from ..errors import OptionError
from ..io import atomic_write, check_writable

#: the explicit engine's search orders, as the plan report names them (``check`` says them PAT's way)
_SEARCH = {"bfs": "breadth first", "dfs": "depth first",
           "best": "best first by an admissible bound (branch and bound)"}


def register(sub) -> None:
    m = sub.add_parser("mission", help="survey missions: generate instances, write the CSP# model")
    msub = m.add_subparsers(dest="mission_command", required=True, parser_class=type(m))
    g = msub.add_parser("generate", help="a seeded random mission (Table 1 style)")
    g.add_argument("--areas", type=int, required=True, help="number of survey areas")
    g.add_argument("--seed", type=int, required=True)
    g.add_argument("--energy-fraction", type=float, default=0.7,
                   help="launch energy as a fraction of visiting every area (default 0.7)")
    g.add_argument("--rendezvous", choices=("optional", "required"), default="required")
    g.add_argument("--critical", type=int, default=0, help="number of critical areas")
    g.add_argument("--obstacles", type=int, default=0)
    g.add_argument("--hostiles", type=int, default=0)
    g.add_argument("--out", help="write the mission here instead of stdout")
    g.set_defaults(func=cmd_generate)
    c = msub.add_parser("to-csp", help="the CSP# model of a mission or a GTN (for gravitas check)")
    c.add_argument("mission", help="a gravitas-survey/1 file, or a GTN as `gravitas plan` takes it")
    c.add_argument("--level", type=int, choices=(1, 2), default=None, help="survey missions: required")
    c.add_argument("--out", help="write the model here instead of stdout")
    c.set_defaults(func=cmd_to_csp)

    p = sub.add_parser("plan", help="plan a survey mission, a GTN or a PDDL problem: reaches goal with max(Lambda)")
    p.add_argument("mission", help="a gravitas-survey/1 file; a GTN: FILE.py[:NAME], MODULE:NAME, a gravitas-gtn/1 "
                                   "FILE.json or FILE.toml (a Python file is run to load it); or DOMAIN.pddl")
    p.add_argument("problem", nargs="?", help="PROBLEM.pddl, when the first file is DOMAIN.pddl")
    p.add_argument("--level", type=int, choices=(1, 2), default=None, help="survey missions: required")
    p.add_argument("--engine", default="explicit", help="explicit (default), smt, maxsat, heuristic, ...")
    p.add_argument("--timeout", type=float, default=None, help="seconds")
    p.add_argument("--reference", metavar="ENGINE", default=None,
                   help="with --engine heuristic: the engine whose proven optimum gives the optimality gap")
    p.add_argument("--no-warm-start", action="store_true",
                   help="with --engine smt: Z3's loop alone, from scratch: no start plan, walk bound or prefix tree "
                        "(Table 1's smt-cold)")
    p.add_argument("--no-dominance", action="store_true",
                   help="with --engine explicit: explore every state, no pruning by resource dominance; "
                        "for a GTN with --engine smt: no window dominance")
    p.add_argument("--no-certificate", action="store_true",
                   help="for a GTN with --engine smt (a survey: --engine gtn-smt): the task-level loop alone, "
                        "no inductive-invariant certificate first")
    p.add_argument("--branch-and-bound", action=argparse.BooleanOptionalAction, default=None,
                   help="with --engine explicit: prune by an admissible bound (default: on where "
                        "the analysis allows it)")
    p.add_argument("--horizon", type=int, default=None,
                   help="GTNs, --engine smt, maxsat or heuristic: plan within this many task executions "
                        "(best within k; the heuristic's step cap)")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--out", help="also write the JSON report here")
    from .progress import add_quiet

    add_quiet(p)
    p.set_defaults(func=cmd_plan)

    v = sub.add_parser("validate", help="replay a plan on the mission model (or on a GTN)")
    v.add_argument("mission", help="a gravitas-survey/1 file, or a GTN as `gravitas plan` takes it")
    v.add_argument("plan", help="a plan (JSON list of steps) or a planner's JSON report")
    v.add_argument("--level", type=int, choices=(1, 2), default=None,
                   help="default: the report's level, else 2 when a step has an entry, else 1")
    v.add_argument("--format", choices=("text", "json"), default="text")
    v.set_defaults(func=cmd_validate)


def load_survey(path: str):
    """The survey mission in ``path``; a file without its ``format`` says what it was read as, and how a GTN
    file would say that it is one (a ``.json`` file is a GTN only by its ``format``)."""
    from ..errors import InputFileError, MissionError
    from ..gtn.load import FORMAT as GTN_FORMAT
    from ..gtn.load import is_gtn_target
    from ..mission import load_mission

    if is_gtn_target(path):
        raise InputFileError(path, "a GTN, not a survey mission: this command takes gravitas-survey/1 files "
                                   "(`gravitas plan`, `goals`, `validate` and `mission to-csp` take GTNs)")
    if path.lower().endswith(".csp"):  # read as JSON it would be "not JSON: Expecting value at line 1 column 1"
        raise InputFileError(path, "a CSP# model, not a survey mission: `gravitas check` checks its assertions "
                                   "and `gravitas goals` reasons about its goals")
    try:
        return load_mission(path)
    except MissionError as exc:
        if exc.field != "format":
            raise
        raise MissionError(exc.path, exc.field, f"{exc.problem} (this file is read as a survey mission, "
                           f"'gravitas-survey/1'; a GTN file says \"format\": \"{GTN_FORMAT}\")") from None


def _emit(text: str, out: str | None) -> None:
    if out:
        atomic_write(out, text)
    else:
        sys.stdout.write(text)


def cmd_generate(args: argparse.Namespace) -> int:
    from ..errors import MissionError, OptionRangeError
    from ..mission import generate_mission
    from ..mission.generate import MAX_AREAS
    from ..mission.spec import mission_from_dict
    from .limits import at_least

    if args.out:
        check_writable(args.out)
    if not 1 <= args.areas <= MAX_AREAS:  # what the engines plan (mission.generate's docstring)
        raise OptionRangeError("--areas", args.areas, "at least 1" if args.areas < 1 else f"at most {MAX_AREAS}")
    if not 0 < args.energy_fraction < math.inf:  # nan and inf too (inf: an OverflowError in the generator)
        raise OptionRangeError("--energy-fraction", args.energy_fraction, "a positive finite number")
    at_least("--seed", args.seed, 0)  # random.Random(-5) is random.Random(5): the same mission under two seeds
    for flag in ("--critical", "--obstacles", "--hostiles"):
        at_least(flag, getattr(args, flag[2:]), 0)
    if args.critical > args.areas:
        raise OptionRangeError("--critical", args.critical, f"at most --areas ({args.areas})")
    m = generate_mission(args.areas, args.seed, energy_fraction=args.energy_fraction,
                         rendezvous=args.rendezvous, critical=args.critical,
                         obstacles=args.obstacles, hostiles=args.hostiles)
    data = m.to_dict()
    try:  # what is written must be a file the reader takes (its numbers within mission.spec.MAX_MAGNITUDE)
        mission_from_dict(data, "the generated mission")
    except MissionError as exc:
        raise OptionError(f"{exc} (from --energy-fraction {args.energy_fraction:g}: lower it)"
                          if exc.field == "energy" else str(exc)) from None
    _emit(json.dumps(data, indent=2) + "\n", args.out)
    return 0


def cmd_to_csp(args: argparse.Namespace) -> int:
    from ..gtn import to_csp
    from ..gtn.load import is_gtn_target, load_gtn
    from ..mission import mission_gtn

    if args.out:
        check_writable(args.out)
    if is_gtn_target(args.mission):
        if args.level is not None:
            raise OptionError("--level is an option for survey missions, not for a GTN")
        gtn = load_gtn(args.mission)
        from ..gtn.semantics import resolve

        funcs = sorted(resolve(gtn).funcs)
        if funcs:  # the text would call them, and `gravitas check` of it says "unknown function"
            raise OptionError(f"{args.mission}: its CSP# model calls Python functions the text cannot define "
                              f"({', '.join(funcs)}: a conversion of an amount that is an expression, or the GTN's "
                              "own functions), so it is not checkable on its own: plan the GTN with `gravitas plan`")
        text = to_csp(gtn)
    else:
        mission = load_survey(args.mission)
        if args.level is None:
            raise OptionError("--level 1|2 is required for a survey mission")
        text = to_csp(mission_gtn(mission, args.level))
    _emit(text if text.endswith("\n") else text + "\n", args.out)
    return 0


def only_with(args: argparse.Namespace, engine: str, what: str) -> None:
    """Refuse an engine's own flag (``what`` says what it is) unless ``--engine engine`` was chosen."""
    if args.engine != engine:
        raise OptionError(f"{what}: use it with --engine {engine}")


def cmd_plan(args: argparse.Namespace) -> int:
    from ..gtn.load import is_gtn_target
    from ..planning import plan
    from .pddl_cmd import is_pddl, plan_pddl

    if args.out:  # before the planner's run, which --out onto a folder had wasted (the report then lost)
        check_writable(args.out)
    if is_pddl(args):
        return plan_pddl(args)
    if is_gtn_target(args.mission):
        from .gtn_plan_cmd import cmd_plan_gtn

        return cmd_plan_gtn(args)
    mission = load_survey(args.mission)  # a file that is not a mission says so before any option of a mission's
    if args.level is None:
        raise OptionError("--level 1|2 is required for a survey mission")
    if args.horizon is not None:
        raise OptionError("--horizon is an option for GTNs (FILE.py:NAME, FILE.toml, gravitas-gtn/1 JSON)")
    options = {}
    if args.reference is not None:
        only_with(args, "heuristic", "--reference gives the heuristic's optimality gap")
        options["reference"] = args.reference
    if args.no_warm_start:
        only_with(args, "smt", "--no-warm-start is an option of the smt engine")
        options["warm_start"] = False
    if args.no_dominance:
        only_with(args, "explicit", "--no-dominance is an option of the explicit engine")
        options["dominance"] = False
    if args.no_certificate:
        only_with(args, "gtn-smt", "--no-certificate is an option of the task-level engine of a survey")
        options["certificate"] = False
    if args.branch_and_bound is not None:
        only_with(args, "explicit", "--branch-and-bound is an option of the explicit engine")
        options["branch_and_bound"] = args.branch_and_bound
    from .limits import seconds
    from .progress import Progress, wanted

    timeout = seconds("--timeout", args.timeout)  # inf: no limit; nan, 0, negative: exit 2
    with Progress("gravitas plan", wanted(args)) as bar:
        bar.set(f"{mission.name or args.mission}, level {args.level}, engine {args.engine}")
        result = plan(mission, args.level, engine=args.engine, timeout=timeout, **options)
    return emit_report(args, result, lambda: format_result(mission, result))


def emit_report(args: argparse.Namespace, result, text: Callable[[], str]) -> int:
    """Print a planner's answer (``--format``; ``text()`` for the text form), write ``--out``: exit 0 with a plan."""
    report = json.dumps(result.as_dict(), indent=2) + "\n"
    if args.out:
        atomic_write(args.out, report)
    sys.stdout.write(report if args.format == "json" else text())
    return 0 if result.plan is not None else 1


def format_result(mission, result) -> str:
    """The text form of a planner's answer: status, plan, Λ, energy, trace."""
    lines = [f"mission {mission.name or mission.source}, level {result.level}, engine {result.engine}: "
             f"{result.status.value}"]
    if result.reason:
        lines.append(f"  ({result.reason})")
    if result.plan is not None:
        lines.append("plan:")
        if not result.plan:
            lines.append("  (empty: stay at the start)")
        lines += [f"  {k + 1}. {s}" for k, s in enumerate(result.plan)]
        lines.append(f"lambda: {result.lambda_}")
        lines.append(f"energy used: {result.energy_used} of {mission.energy}")
        lines.append(f"trace: <init -> {' -> '.join(result.trace)}>" if result.trace else "trace: <init>")
    if "gap" in result.extra:
        lines.append(f"optimality gap: {result.extra['gap']} ({result.extra['gap_percent']} %) "
                     f"below the proven optimum {result.extra['optimum']}")
    if "rejected" in result.extra:
        lines.append(f"rejected plans: {result.extra['rejected']}")
    st = result.stats
    if st is not None:
        if st.states is not None:
            lines.append(f"states: {st.states}")
        from ..encode.certificate import SEARCH

        if st.search == SEARCH:  # gtn-smt's certificate: its bound is the invariant's one step, as for GTNs
            lines.append(f"proof: {st.bound_reason}")
        elif st.horizon is not None:
            unit = "task executions" if result.engine.startswith("gtn-") else "decisions"
            lines.append(f"horizon: {st.horizon} {unit} (complete bound: {st.bound_reason})")
            lines.append(f"encoding: {st.variables} decision variables, {st.clauses} assertions, "
                         f"encode {st.encode_seconds:.3f} s, solve {st.solve_seconds:.3f} s")
        if st.search:
            lines.append(f"search: {_SEARCH.get(st.search, st.search)}")
        if st.peak_memory_bytes:
            lines.append(f"peak memory: {st.peak_memory_bytes / 2**20:.0f} MB")
    lines.append(f"time: {result.seconds:.3f} s")
    return "\n".join(lines) + "\n"


def cmd_validate(args: argparse.Namespace) -> int:
    from ..gtn.load import is_gtn_target
    from ..mission import plan_from_json, validate
    from ..result import claimed_mismatch

    if is_gtn_target(args.mission):
        from .gtn_plan_cmd import cmd_validate_gtn

        return cmd_validate_gtn(args)
    mission = load_survey(args.mission)
    from ..io import read_json

    data = read_json(args.plan)
    level = args.level or _level_of(data)
    plan = plan_from_json(data, mission, level, args.plan)
    v = validate(mission, level, plan)
    # a report's own figures must be the plan's: a valid plan under a wrong Λ is not a checked report
    claim = claimed_mismatch(data, {"lambda": v.lambda_, "energy_used": v.energy_used}) if v.ok else None
    ok = v.ok and claim is None
    if args.format == "json":
        out = {"ok": ok, "level": level, "lambda": v.lambda_, "energy_used": v.energy_used,
               "energy_left": v.energy_left, "trace": list(v.trace)}
        if not v.ok:
            out.update(failed_step=v.failed_step, step=v.step, guard=v.guard, reason=v.reason)
        elif claim:
            out.update(reason=claim)
        sys.stdout.write(json.dumps(out, indent=2) + "\n")
    else:
        sys.stdout.write(("plan validates: " if ok else "plan does not validate: ") + (claim or v.describe()) + "\n")
    return 0 if ok else 1


def _level_of(data) -> int:
    if isinstance(data, dict):
        if data.get("level") in (1, 2):
            return data["level"]
        data = data.get("plan")
    if isinstance(data, list) and any(isinstance(s, dict) and "entry" in s for s in data):
        return 2
    return 1
