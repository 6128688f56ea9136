"""``gravitas plan`` for GTNs: a Python file or module, or a declarative gravitas-gtn/1 file.

Reached from the plan command (:mod:`.mission_cmds`) when its target names a GTN
(:func:`gravitas_smt.gtn.load.is_gtn_target`). Exit 0 with a plan (``optimal``/``feasible``),
1 without one, 2 on bad input.
"""

from __future__ import annotations

import argparse
import time

from ..errors import ModelError, OptionError, TimeLimitError
from .limits import at_least, seconds


def cmd_plan_gtn(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..gtn.load import in_file, is_declarative, load_gtn
    from ..gtn_plan import GTN_ENGINES, GtnPlanResult, plan_gtn
    from ..result import Status
    from .mission_cmds import emit_report, only_with

    if args.level is not None:
        raise OptionError("--level is an option for survey missions, not for a GTN")
    if args.reference is not None:
        raise OptionError("--reference is an option for survey missions, not for a GTN")
    if args.problem is not None:
        raise OptionError(f"{args.problem}: a second file is for PDDL (DOMAIN.pddl PROBLEM.pddl), not for a GTN")
    if args.branch_and_bound is not None:
        raise OptionError("--branch-and-bound is an option for survey missions and CSP# models, not for a GTN")
    timeout = seconds("--timeout", args.timeout)  # inf: no limit; nan, 0, negative: exit 2
    if args.engine not in GTN_ENGINES:
        raise OptionError(f"unknown engine {args.engine!r} for a GTN; choose one of {', '.join(GTN_ENGINES)}")
    options = {}
    if args.horizon is not None:
        if args.engine not in ("smt", "maxsat", "heuristic"):  # the heuristic's step cap
            raise OptionError("--horizon bounds the task executions of a plan: use it with --engine smt, maxsat "
                              "or heuristic")
        options["horizon"] = at_least("--horizon", args.horizon, 0)
    if args.no_warm_start:
        only_with(args, "smt", "--no-warm-start is an option of the smt engine")
        options["warm_start"] = False
    if args.no_dominance:
        only_with(args, "smt", "--no-dominance turns off the smt engine's window dominance for a GTN")
        options["window"] = False
    if args.no_certificate:
        only_with(args, "smt", "--no-certificate is an option of the smt engine")
        options["certificate"] = False
    t0 = time.monotonic()
    try:  # the limit covers the load: a Python GTN's own code may take any time (gtn.load.load_gtn)
        gtn = load_gtn(args.mission, timeout)
    except TimeLimitError as exc:
        result = GtnPlanResult(Status.UNKNOWN, args.engine, seconds=time.monotonic() - t0, reason=exc.message)
        return emit_report(args, result, lambda: _unloaded_text(args.mission, result))
    left = None if timeout is None else max(timeout - (time.monotonic() - t0), 1e-6)
    try:
        result = plan_gtn(gtn, engine=args.engine, timeout=left, **options)
    except ModelError as exc:  # a task's guard or effect went wrong: in a gravitas-gtn/1 file, name its field
        if is_declarative(args.mission):
            raise in_file(args.mission, list(gtn.tasks), exc) from None
        raise
    if left is not None and result.reason:  # the limit as given, not the part of it the planner had
        result = replace(result, reason=result.reason.replace(f"{left:g} s", f"{timeout:g} s"))
    return emit_report(args, result, lambda: format_gtn_result(gtn, result))


def _unloaded_text(target: str, result) -> str:
    """The text form of an answer given before the GTN was loaded (the time limit fell while its code ran)."""
    return (f"GTN {target}, engine {result.engine}: {result.status.value}\n  ({result.reason})\n"
            f"time: {result.seconds:.3f} s\n")


def format_gtn_result(gtn, result) -> str:
    """The text form: status and engine, the plan by task name, Λ, each resource left, the bound."""
    from ..encode.certificate import SEARCH
    from ..encode.maxsat_cert import SEARCH as SAT_SEARCH
    from .runs import plan_lines, runs_text

    lines = [f"GTN {gtn.name or gtn.root}, engine {result.engine}: {result.status.value}"]
    st = result.stats
    reason = result.reason
    if reason and st is not None and st.bound_reason and st.bound_reason in reason:
        # the bound's own words come on the horizon or proof line; what an answer without a plan adds to them
        # ("no plan within 4 task executions") is still said here
        head = reason.replace(f" ({st.bound_reason})", "").replace(st.bound_reason, "").rstrip(" :")
        reason = head if result.plan is None and head else None
    if reason:
        lines.append(f"  ({reason})")
    if result.plan is not None:
        lines.append("plan:")
        if not result.plan:
            lines.append("  (empty)")
        lines += plan_lines(result.plan)  # a run of one task or block as one line (the heuristic's cap: 1,000)
        lines.append(f"lambda: {result.lambda_}")
        for r in gtn.resources:
            lines.append(f"{r.name} left: {result.resources.get(r.name)} of {r.initial}")
        lines.append(f"trace: <init -> {runs_text(result.trace)}>" if result.trace else "trace: <init>")
    if st is not None:
        if st.search in (SEARCH, SAT_SEARCH):  # its bound is the invariant's one step, not a number of task executions
            lines.append(f"proof: {st.bound_reason}")
        elif st.horizon is not None:
            kind = "complete bound" if st.bound is not None else "not a complete bound"
            lines.append(f"horizon: {st.horizon} task executions ({kind}: {st.bound_reason})")
        if st.states is not None:
            lines.append(f"states: {st.states}")
        if st.search:
            lines.append(f"search: {st.search}")
        if st.peak_memory_bytes:
            lines.append(f"peak memory: {st.peak_memory_bytes / 2**20:.0f} MB")
    lines.append(f"time: {result.seconds:.3f} s")
    return "\n".join(lines) + "\n"


def cmd_validate_gtn(args: argparse.Namespace) -> int:
    """``gravitas validate GTN PLAN.json``: a plan (a ``gravitas plan --format json`` report of the GTN, or a
    list of task names) replayed on the GTN's semantics and on its transition system, as every engine's plan
    is before it is printed; a report's ``lambda`` and ``resources_left`` must be the replay's."""
    import json
    import sys

    from ..errors import InputFileError
    from ..gtn.load import in_file, is_declarative, load_gtn
    from ..gtn_plan import replay_gtn
    from ..io import read_json
    from ..result import claimed_mismatch

    if args.level is not None:
        raise OptionError("--level is an option for survey missions, not for a GTN")
    gtn = load_gtn(args.mission)
    data = read_json(args.plan)
    steps = data.get("plan") if isinstance(data, dict) else data
    if isinstance(data, dict) and "plan" not in data:
        raise InputFileError(args.plan, "a GTN plan report has a \"plan\" list (gravitas plan GTN --format json)")
    if not isinstance(steps, list):
        raise InputFileError(args.plan, "expected a list of task names or of {\"name\": ...} steps, or a report")
    names = []
    for i, st in enumerate(steps):
        name = st.get("name") if isinstance(st, dict) else st
        if not isinstance(name, str):
            raise InputFileError(args.plan, f"plan[{i}]: a task name (a string, or a step with \"name\")")
        names.append(name)
    try:
        rp = replay_gtn(gtn, tuple(names))
    except ModelError as exc:  # the plan makes the model fault: bad input, named by the file's field
        if is_declarative(args.mission):
            raise in_file(args.mission, list(gtn.tasks), exc) from None
        raise
    claim = claimed_mismatch(data, {"lambda": rp.lambda_, "resources_left": rp.resources or None}) if rp.ok else None
    ok = rp.ok and claim is None
    if rp.ok:
        left = ", ".join(f"{r} {v}" for r, v in rp.resources.items())
        what = claim or f"valid: lambda {rp.lambda_}" + (f", left {left}" if left else "")
    else:
        k = rp.failed_at if rp.failed_at is not None else len(names)
        what = f"step {k + 1} ({names[k]}): {rp.reason}" if k < len(names) else rp.reason
    if args.format == "json":
        out = {"ok": ok, "lambda": rp.lambda_ if rp.ok else None, "resources_left": rp.resources if rp.ok else None,
               "tasks": names}
        if not ok:
            out.update(failed_step=rp.failed_at, reason=claim or rp.reason)
        sys.stdout.write(json.dumps(out, indent=2) + "\n")
    else:
        sys.stdout.write(("plan validates: " if ok else "plan does not validate: ") + what + "\n")
    return 0 if ok else 1
