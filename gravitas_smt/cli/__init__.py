"""The ``gravitas`` command line.

Each command group lives in its own module with ``register(subparsers)``,
which adds its sub-commands and sets ``func`` on them; :data:`COMMANDS` lists
the modules (a plain registry, as the house style asks). ``main`` turns every
:class:`~gravitas_smt.errors.InputError` into a diagnostic on stderr and exit
code 2 (so is an ``OSError`` on a file the user named, e.g. an unwritable ``--out``), and any other
exception (a bug) into its traceback and exit code 3, never 1, which a script reads as an answer:
exit 0 means the answer holds (or the job succeeded), 1 that a checked
property is violated or a plan is infeasible, 2 bad input, 3 an internal error
(always a bug).

Ctrl-C (SIGINT) is ``interrupted`` and exit code 130 wherever it falls, no answer printed and no output
file written: Z3 catches SIGINT itself while it solves and returns ``unknown`` ("interrupted from
keyboard"), which an engine would report as an undecided answer (exit 1), so while a command runs
:func:`_z3_interrupts` turns that ``unknown`` back into the :class:`KeyboardInterrupt` it was; and an
interrupt that falls inside a ctypes call reaches Python as ``ctypes.ArgumentError`` naming it.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
from collections.abc import Iterator, Sequence

from ..errors import GravitasError, InputError, ModelError, SolverError

#: command modules, in the order their commands appear in ``--help``
COMMANDS: tuple[str, ...] = (
    "gravitas_smt.cli.csp_cmds",  # parse, check
    "gravitas_smt.cli.mission_cmds",  # mission generate|to-csp, plan, validate
    "gravitas_smt.cli.goals_cmd",  # goals
    "gravitas_smt.cli.verify_cmd",  # verify
    "gravitas_smt.cli.sim_cmds",  # simulate
    "gravitas_smt.cli.bench_cmd",  # bench table1, campaign
    "gravitas_smt.cli.view_cmd",  # view
)


class _Parser(argparse.ArgumentParser):
    """argparse, but an impossible option is exit code 2 through our own error path."""

    def error(self, message: str):  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="gravitas",
        description="Planning and goal reasoning for autonomous vehicles from checked models: "
        "CSP# and Goal Task Networks, explicit-state and Z3/PySAT engines.",
        epilog="exit codes: 0 holds / done, 1 violated / infeasible, 2 bad input, 3 internal error",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


#: Z3's reason for an ``unknown`` when its own SIGINT handler cancelled the check
Z3_INTERRUPTED = "interrupted from keyboard"


@contextlib.contextmanager
def _z3_interrupts() -> Iterator[None]:
    """While open, a Z3 ``check`` that Ctrl-C cancelled raises :class:`KeyboardInterrupt` instead of answering
    ``unknown``; the methods are restored on leaving (``main`` may run many times in one process)."""
    import z3  # every command imports it already (the engines, the parser's checks)

    saved = {cls: cls.check for cls in (z3.Solver, z3.Optimize)}

    def wrap(check):
        def checked(self, *args, **kwargs):
            r = check(self, *args, **kwargs)
            if r == z3.unknown and self.reason_unknown() == Z3_INTERRUPTED:
                raise KeyboardInterrupt
            return r

        return checked

    for cls, check in saved.items():
        cls.check = wrap(check)
    try:
        yield
    finally:
        for cls, check in saved.items():
            cls.check = check


def _interrupted(exc: BaseException) -> bool:
    """A KeyboardInterrupt that reached Python inside a ctypes call (Z3's, PySAT's) as ``ArgumentError``."""
    import ctypes

    return isinstance(exc, ctypes.ArgumentError) and "KeyboardInterrupt" in str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = make_parser().parse_args(argv)
        with _z3_interrupts():
            return int(args.func(args) or 0)
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        return 2
    except (InputError, ModelError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:  # a limit or a solver's "unknown" left a question unanswered: no bug
        print(f"undecided: {exc}", file=sys.stderr)
        return 1
    except GravitasError as exc:
        print(f"internal error: {exc}", file=sys.stderr)
        return 3
    except BrokenPipeError:
        # the reader went away (``gravitas check ... | head``): not an error of ours
        _silence_stdout()
        return 0
    except OSError as exc:  # a file the user named cannot be read or written: bad input, not a bug
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - not bad input, not an answer: a bug, exit 3 as the README says
        if _interrupted(exc):
            print("interrupted", file=sys.stderr)
            return 130
        import traceback

        traceback.print_exc()
        print(f"internal error (a bug in gravitas_smt, please report it with the command): "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 3


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that Python's exit-time flush cannot raise again."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
