"""``gravitas parse`` and ``gravitas check``: read a CSP# model, answer its assertions.

``gravitas check MODEL.csp`` answers every ``#assert`` of the model (or only
the N-th, 1-based, with ``--assert N``) and prints each answer in PAT's
layout, or as JSON (``--format json``: one object, its ``assertions`` a list of the answers;
:func:`report`). Exit code 0 when every checked assertion
is VALID, 1 when one is NOT VALID or a limit left it INCONCLUSIVE, 2 on bad
input or a model error (e.g. a write outside a declared range). ``--engine maxsat``
(:mod:`gravitas_smt.encode.block_maxsat`) answers ``reaches`` assertions of the models in
its fragment; for another it says on stderr what is outside (exit 2). An assertion
of an unsupported kind (``refines``) is reported on stderr and the others are
still checked; the exit code is then 2.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..csp.ast import Assertion, AssertKind
from ..errors import OptionError, UnknownOptionError, UnsupportedError
from ..explicit.store import DEFAULT_MAX_STATES
from ..result import CheckResult, Verdict

_SEARCH_NAMES = {
    "bfs": "Shortest Witness Trace using Breadth First Search",
    "dfs": "First Witness Trace using Depth First Search",
    "best": "Optimal Witness Trace using Best First Search by an Admissible Bound",
    "product-scc": "Strongly Connected Component Based Search (Büchi product)",
    "subsets": "Subset Construction over the Explored State Graph",
}


#: an engine option -> the flag that sets it, where the two are not spelled alike
FLAGS = {"dominance": "--no-dominance", "certificate": "--no-certificate", "resources": "--resource"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("parse", help="parse and resolve a CSP# model (exit 0 when it is well formed)")
    p.add_argument("model", help="a .csp file")
    add_allow_import(p)
    p.set_defaults(func=run_parse)

    from ..api import ENGINES

    c = sub.add_parser("check", help="check the assertions of a CSP# model")
    c.add_argument("model", help="a .csp file")
    c.add_argument("--assert", dest="index", type=int, metavar="N", help="check only the N-th assertion (1-based)")
    c.add_argument("--engine", default="explicit", choices=sorted(ENGINES))
    c.add_argument("--search", choices=("bfs", "dfs"), help="explicit engine: breadth- or depth-first (default bfs)")
    c.add_argument("--format", default="text", choices=("text", "json"))
    c.add_argument(
        "--max-states",
        type=int,
        metavar="N",
        help=f"explicit engine: stop (inconclusive) after N states (default {DEFAULT_MAX_STATES:,}; 0: no limit)",
    )
    c.add_argument("--timeout", type=float, metavar="S",
                   help="stop (inconclusive) after S seconds per assertion; loading the model has its own S")
    c.add_argument("--max-horizon", type=int, metavar="K",
                   help="smt and maxsat engines: unroll at most K steps (an answer within K only, unless a proven "
                        "plan-length bound is at most K)")
    c.add_argument("--no-dominance", action="store_true",
                   help="explicit engine: explore every state, no pruning by resource dominance; "
                        "smt and maxsat engines: no window dominance")
    c.add_argument("--no-certificate", action="store_true",
                   help="smt engine, reaches ... with max/min: no inductive-invariant certificate first, "
                        "the Λ > best loop over the unrolling alone; maxsat engine: no SAT certificate first, "
                        "the linear search over the complete horizon alone")
    c.add_argument("--branch-and-bound", action=argparse.BooleanOptionalAction, default=None,
                   help="explicit engine, reaches ... with max/min: prune by an admissible bound where the "
                        "analysis allows it (default: on there)")
    c.add_argument("--resource", action="append", default=[], metavar="NAME",
                   help="explicit engine: NAME must be proven a resource (repeatable; refused when it is not)")
    add_allow_import(c)
    from .progress import add_quiet

    add_quiet(c)
    c.set_defaults(func=run_check)


def add_allow_import(p: argparse.ArgumentParser) -> None:
    """``--allow-import MODULE`` (repeatable): the Python modules a model may ``#import``."""
    p.add_argument(
        "--allow-import",
        dest="allow_imports",
        action="append",
        default=[],
        metavar="MODULE",
        help="let the model #import this Python module (importing runs its code; PAT.Math needs no flag)",
    )


def _load(args: argparse.Namespace):
    from ..csp import load_model

    _not_a_gtn_or_mission(args.model)
    return load_model(args.model, allow_imports=args.allow_imports)


def _not_a_gtn_or_mission(path: str) -> None:
    """A GTN or a survey mission given where a CSP# model is expected says which commands take it (before, the
    CSP# parser's "syntax error: unexpected '{'" at 1:1)."""
    from pathlib import Path

    from ..errors import InputFileError
    from ..gtn.load import is_gtn_target

    if is_gtn_target(path) and not path.endswith(".csp"):
        raise InputFileError(path, "a GTN, not a CSP# model: `gravitas plan` plans it, and `gravitas mission to-csp "
                                   "GTN` writes its CSP# model for `gravitas check`")
    if path.endswith(".json") and Path(path).is_file():
        try:
            head = Path(path).read_bytes()[:4096].decode("utf-8-sig", "replace").lstrip()
        except OSError:
            return
        if head.startswith(("{", "[")):
            raise InputFileError(path, "a JSON file, not a CSP# model: a survey mission is planned by `gravitas "
                                       "plan M --level 1|2`, and `gravitas mission to-csp M --level N` writes its "
                                       "CSP# model for `gravitas check`")


def run_parse(args: argparse.Namespace) -> int:
    model = _load(args)
    print(
        f"{args.model}: {len(model.processes)} processes, {len(model.variables)} variables, "
        f"{len(model.assertions)} assertions"
    )
    return 0


def run_check(args: argparse.Namespace) -> int:
    from .. import budget
    from ..api import check
    from .limits import at_least, seconds

    timeout = seconds("--timeout", args.timeout)  # inf: no limit
    at_least("--max-states", args.max_states, 0)  # 0: no limit
    try:  # the limits hold while the model loads too (huge replications, arrays)
        with budget.limited(timeout, args.max_states or None):
            model = _load(args)
    except budget.LimitReached as exc:
        return _not_loaded(args, exc.reason)
    assertions: list[Assertion] = list(model.assertions)
    if args.index is not None:
        if not 1 <= args.index <= len(assertions):
            raise OptionError(f"--assert {args.index}: the model has {len(assertions)} assertions")
        assertions = [assertions[args.index - 1]]
    if not assertions:
        raise OptionError(f"{args.model} has no #assert to check")
    # only what the user gave: an option the engine does not take is an OptionError (exit 2)
    options = {"timeout": timeout}
    if args.max_states is not None:
        options["max_states"] = args.max_states or None
    if args.search is not None:
        options["search"] = args.search
    if args.max_horizon is not None:
        at_least("--max-horizon", args.max_horizon, 0)
        options["max_horizon"] = args.max_horizon
    if args.no_dominance:
        options["dominance"] = False
    if args.no_certificate:
        options["certificate"] = False
    if args.branch_and_bound is not None:
        options["branch_and_bound"] = args.branch_and_bound
    if args.resource:
        options["resources"] = tuple(args.resource)
    from .progress import Progress, wanted

    results = []
    skipped: list[dict[str, str]] = []
    unsupported = 0
    bar = Progress("gravitas check", wanted(args))
    for i, a in enumerate(assertions, 1):
        try:
            bar.set(f"assertion {i}/{len(assertions)}: {a.text}")
            with bar:
                r = check(model, a, engine=args.engine, **options)
        except UnknownOptionError as exc:  # name the flags the user typed
            flags = ", ".join(FLAGS.get(k, "--" + k.replace("_", "-")) for k in exc.unknown)
            raise OptionError(f"{flags}: not an option of --engine {args.engine} ({exc})") from None
        except (UnsupportedError, OptionError) as exc:
            # one assertion this engine does not check (refines; deadlockfree with --engine smt); the others
            # still are, and the exit code is 2
            print(f"error: {a.text}: {exc}", file=sys.stderr)
            skipped.append({"assertion": a.text, "reason": str(exc)})
            unsupported += 1
            continue
        results.append(r)
        if args.format == "text":
            print(render(r, a.kind))
            sys.stdout.flush()
    if args.format == "json":
        print(json.dumps(report(args.model, results, skipped, one=len(assertions) == 1, engine=args.engine),
                         indent=2))
    if unsupported:
        return 2
    return 0 if all(r.verdict is Verdict.VALID for r in results) else 1


def report(model: str, results: list[CheckResult], skipped: list[dict[str, str]], one: bool,
           engine: str = "explicit") -> dict:
    """``check --format json``: always one object, ``{"model", "verdict", "assertions": [answer, ...],
    "skipped": [{"assertion", "reason"}, ...]}``; ``verdict`` is the whole check's (VALID when every
    assertion is, NOT VALID when one is not, else INCONCLUSIVE). When one assertion was asked for (a model
    with one, or ``--assert N``), its answer's fields are also at the top (``assertion``, ``witness``,
    ``loop``, ``value``, ``reason``, ``stats``), the object the command printed before the list was added.

    >>> from gravitas_smt.result import Stats
    >>> r = CheckResult("P() deadlockfree", Verdict.VALID, Stats(engine="explicit"))
    >>> d = report("m.csp", [r], [], one=True)
    >>> d["verdict"], d["assertion"], [a["assertion"] for a in d["assertions"]]
    ('VALID', 'P() deadlockfree', ['P() deadlockfree'])
    >>> sorted(report("m.csp", [r, r], [], one=False))
    ['assertions', 'model', 'skipped', 'verdict']
    """
    verdicts = {r.verdict for r in results}
    if Verdict.NOT_VALID in verdicts:
        verdict = Verdict.NOT_VALID
    elif verdicts == {Verdict.VALID} and not skipped:
        verdict = Verdict.VALID
    else:
        verdict = Verdict.INCONCLUSIVE
    answers = [r.as_dict() for r in results]
    out: dict = {"model": model, "verdict": verdict.value}
    if one and answers:
        out.update(answers[0])
    elif one and skipped:  # the one assertion not checked: its keys all the same (as a model not loaded has them)
        out.update(assertion=skipped[0]["assertion"], witness=None, loop=None, value=None,
                   reason=skipped[0]["reason"], stats={"engine": engine})
    out.update(assertions=answers, skipped=skipped)
    return out


def _not_loaded(args: argparse.Namespace, reason: str) -> int:
    """A limit ran out while the model loaded: no assertion was checked (inconclusive, exit 1)."""
    if args.format == "json":
        # the shape of every other answer (:func:`report`, one answer's keys included), no assertion checked
        print(json.dumps({"model": args.model, "assertion": None, "verdict": Verdict.INCONCLUSIVE.value,
                          "witness": None, "loop": None, "value": None, "reason": f"{reason} (loading the model)",
                          "stats": {"engine": args.engine}, "assertions": [], "skipped": []}, indent=2))
    else:
        print("=" * 55)
        print(f"Model: {args.model}")
        print("********Verification Result********")
        print("No assertion was checked: NEITHER PROVED NOR DISPROVED.")
        print(f"Reason: {reason} (loading the model)")
    return 1


def _dominance_lines(s) -> list[str]:
    """The explicit engine's resource-dominance pruning, when it was used (PAT has no such line)."""
    out = []
    if s.extra.get("dominance") is True:
        dropped = s.extra.get("dominated_states", 0) + s.extra.get("retired_states", 0)
        out.append(f"Dominance Pruning: on, resources {', '.join(s.extra.get('resources', []))} "
                   f"({dropped} states pruned; --no-dominance explores every state)")
    if s.extra.get("branch_and_bound") is True:
        cut = s.extra.get("bound_pruned_states", 0) + s.extra.get("bound_pruned_frontier", 0)
        out.append(f"Branch and Bound: on, {s.extra.get('bound_flags', 0)} once-flags, budgets "
                   f"{', '.join(s.extra.get('bound_budgets', [])) or 'none'} ({cut} states cut by the bound, "
                   f"{s.extra.get('bound_dead_states', 0)} that reach no goal"
                   + (f"; first incumbent {s.extra['dive_value']}" if s.extra.get("dive_value") is not None else "")
                   + ")")
    return out


def trace_text(events, loop=None) -> str:
    """PAT's trace notation: ``<init -> a -> b>``, a lasso as ``<init -> a -> (b -> c)*>``.

    >>> trace_text(["a", "b"]), trace_text(["a"], ["b", "c"]), trace_text([])
    ('<init -> a -> b>', '<init -> a -> (b -> c)*>', '<init>')
    """
    parts = ["init", *events]
    if loop:
        parts.append("(" + " -> ".join(loop) + ")*")
    return "<" + " -> ".join(parts) + ">"


def render(r: CheckResult, kind: AssertKind) -> str:
    """The answer as PAT prints it: result, trace, setting and statistics."""
    lines = ["=" * 55, f"Assertion: {r.assertion}", "********Verification Result********"]
    if r.verdict is Verdict.VALID:
        lines.append(f"The Assertion ({r.assertion}) is VALID.")
        if r.reason:  # a bounded answer (an optimum not proven): say why
            lines.append(f"Reason: {r.reason}")
    elif r.verdict is Verdict.NOT_VALID:
        lines.append(f"The Assertion ({r.assertion}) is NOT valid.")
    else:
        lines.append(f"The Assertion ({r.assertion}) is NEITHER PROVED NOR DISPROVED.")
        lines.append(f"Reason: {r.reason}")
    if r.witness is not None:
        lines.append(_trace_intro(r, kind))
        lines.append(trace_text(r.witness, r.loop))
        if r.loop == ():
            lines.append("(the last state has no move and repeats forever)")
    s = r.stats
    lines += [
        "",
        "********Verification Setting********",
        "Admissible Behavior: All",
        f"Search Engine: {_SEARCH_NAMES.get(s.search or '', s.search or s.engine)}",
        "System Abstraction: False",
        *_dominance_lines(s),
        "",
        "********Verification Statistics********",
    ]
    if s.states is not None or s.horizon is None:  # an explicit search; the SMT engine visits no states
        lines += [
            f"Visited States:{s.states if s.states is not None else 0}",
            f"Total Transitions:{s.transitions if s.transitions is not None else 0}",
        ]
    if s.horizon is not None:
        lines.append(f"Horizon:{s.horizon}")
        if s.bound is not None:
            lines.append(f"Complete Bound:{s.bound} ({s.bound_reason})")
        if s.variables is not None:
            lines.append(f"Solver Variables:{s.variables}  Assertions:{s.clauses}")
    lines.append(f"Time Used:{s.seconds:.7f}s")
    if s.peak_memory_bytes is not None:
        lines.append(f"Estimated Memory Used:{s.peak_memory_bytes / 1000:.3f}KB")
    if s.states and s.seconds:
        lines.append(f"States per Second:{s.states / s.seconds:.0f}")
    lines.append("")
    return "\n".join(lines)


def _trace_intro(r: CheckResult, kind: AssertKind) -> str:
    if kind is AssertKind.REACHES:
        if r.value is not None and r.reason:
            return f"The following trace leads to a state where the condition is satisfied with the value {r.value}."
        if r.value is not None:
            return f"The following trace leads to a state where the condition is satisfied with the optimal value {r.value}."
        return "The following trace leads to a state where the condition is satisfied."
    if kind is AssertKind.DEADLOCKFREE:
        return "The following trace leads to a deadlock situation."
    if kind is AssertKind.DIVERGENCEFREE:
        return "The following trace leads to a divergence (a cycle of tau steps)."
    if kind is AssertKind.NONTERMINATING:
        return "The following trace leads to a state without moves (terminated or deadlocked)."
    if kind is AssertKind.DETERMINISTIC:
        return "After the following trace the last event may be refused (nondeterminism)."
    return "A counterexample is presented as follows."
