"""``gravitas verify MISSION.json --level 1|2``: the safety lemmas of the mission model.

Prints each lemma, its verdict, the method(s) and, for a violated lemma, the
counterexample trace (replayed on the model). ``--drop-guard`` checks a
mutated model (a guard removed) to show that the lemma depends on it.

Exit codes: 0 every checked lemma proven, 1 a lemma violated (or not
decided within the limits), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..result import Verdict


def register(sub) -> None:
    from ..verify.lemmas import ALIASES, BY_NAME
    from ..verify.verifier import METHODS

    v = sub.add_parser("verify", help="prove the safety lemmas of a mission's planning model")
    v.add_argument("mission")
    v.add_argument("--level", type=int, choices=(1, 2), required=True)
    v.add_argument(
        "--lemma",
        choices=sorted([*BY_NAME, *ALIASES]),
        default=None,
        help="one lemma (default: all three)",
    )
    v.add_argument(
        "--method",
        choices=METHODS,
        default="both",
        help="explicit (BFS), induction (k-induction with Z3) or both, which must agree (default)",
    )
    v.add_argument(
        "--drop-guard",
        action="append",
        default=[],
        metavar="GUARD",
        help="check the model with this guard removed (energy, clearance, hostile, visited)",
    )
    v.add_argument("--max-k", type=int, default=80, help="deepest k-induction step (default 80)")
    v.add_argument("--timeout", type=float, default=None, help="seconds per lemma and method")
    v.add_argument("--format", choices=("text", "json"), default="text")
    from .progress import add_quiet

    add_quiet(v)
    v.set_defaults(func=cmd_verify)


def cmd_verify(args: argparse.Namespace) -> int:
    from ..verify.verifier import verify
    from .limits import at_least, seconds
    from .progress import Progress, wanted

    at_least("--max-k", args.max_k, 0)
    timeout = seconds("--timeout", args.timeout)

    from .mission_cmds import load_survey

    mission = load_survey(args.mission)
    with Progress("gravitas verify", wanted(args)) as bar:
        bar.set(f"{args.lemma or 'all lemmas'}, level {args.level}, method {args.method}")
        results = verify(
            mission,
            args.level,
            args.lemma,
            args.method,
            drop_guards=args.drop_guard,
            max_k=args.max_k,
            timeout=timeout,
        )
    if args.format == "json":
        out = {
            "mission": mission.name,
            "level": args.level,
            "results": [r.as_dict() for r in results],
        }
        sys.stdout.write(json.dumps(out, indent=2) + "\n")
    else:
        for r in results:
            sys.stdout.write(_text(r))
    return 0 if all(r.verdict is Verdict.VALID for r in results) else 1


def _text(r) -> str:
    lines = [
        f"{r.ltl}: {r.verdict.value}  (method {r.method}, level {r.level}"
        + (f", guards dropped: {', '.join(r.drop_guards)}" if r.drop_guards else "")
        + ")"
    ]
    for name in ("explicit", "induction"):
        d = r.details.get(name)
        if d:
            what = f"{d['states']} states" if name == "explicit" else f"k = {d['k']}"
            lines.append(
                f"    {name}: {d['verdict']}, {what}, {d['seconds']:.3f} s"
                + (f" -- {d['reason']}" if d.get("reason") else "")
            )
    if r.trace is not None:
        lines.append(f"    counterexample ({len(r.trace)} steps): <init -> {' -> '.join(r.trace)}>")
    if "adds no reachable state" in r.reason:
        why = next(n for n in r.reason.split("; ") if "adds no reachable state" in n)
        lines.append(f"    note: {why}")
    if "added" in r.reason:
        lines.append(
            "    note: checked with an optional reporting task added (the mission has none)"
        )
    return "\n".join(lines) + "\n"
