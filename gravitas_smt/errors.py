"""One error tree for the whole pipeline.

Every exception the library raises on purpose derives from :class:`GravitasError`.
Exceptions take structured arguments (a :class:`Span`, a name, an expected
value) and build their message themselves, so a position is never flattened
into a string and lost. The CLI turns any ``GravitasError`` into a diagnostic
on stderr and exit code 2; a Python traceback is always a bug.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Span:
    """A region of a source file: 1-based line and column of its start (and end)."""

    file: str | None
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.file or '<input>'}:{self.line}:{self.column}"


def source_context(text: str, line: int, column: int) -> str:
    """The source line at ``line`` with a caret under ``column`` (both 1-based)."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return ""
    src = lines[line - 1].expandtabs(1)
    col = max(column - 1, 0)
    if len(src) > _WIDE:  # a very long line (a generated one): the part around the caret
        start = max(0, min(col - _WIDE // 2, len(src) - _WIDE))
        head = "..." if start else ""
        tail = "..." if start + _WIDE < len(src) else ""
        src, col = head + src[start : start + _WIDE] + tail, col - start + len(head)
    return f"    {src}\n    {' ' * col}^"


_WIDE = 160  # the widest source line an error shows whole


class GravitasError(Exception):
    """Root of every error the library raises on purpose.

    ``span`` locates the error in a source file where one is known; ``context``
    is the offending source line with a caret under the column.
    """

    def __init__(self, message: str, span: Span | None = None, context: str = "") -> None:
        self.message = message
        self.span = span
        self.context = context
        super().__init__(self.render())

    def render(self) -> str:
        where = f"{self.span}: " if self.span else ""
        tail = f"\n{self.context}" if self.context else ""
        return f"{where}{self.message}{tail}"


class InputError(GravitasError):
    """Bad input of any kind: the CLI answers these with exit code 2."""


class ParseError(InputError):
    """Text that does not follow the grammar (CSP#, LTL, expressions)."""


class SemanticError(InputError):
    """Text that parses but does not make sense: unknown names, arity, types, scope."""


class UnsupportedError(InputError):
    """A construct or library this project decided not to support; the message names it."""

    def __init__(self, construct: str, span: Span | None = None, context: str = "") -> None:
        self.construct = construct
        super().__init__(f"unsupported: {construct}", span, context)


class ImportNotAllowedError(UnsupportedError):
    """``#import "module";`` of a Python module the caller did not allow.

    Importing a module runs its code, and a model file is data that people
    share: a Python import happens only for the names given with
    ``--allow-import MODULE`` (API: ``allow_imports=``). ``PAT.Math`` is built in.
    """

    def __init__(self, module: str, span: Span | None = None, context: str = "") -> None:
        self.module = module
        super().__init__(
            f"library {module}: importing a Python module runs its code, so it is refused "
            f"unless allowed (--allow-import {module}; API: allow_imports={{{module!r}}})",
            span,
            context,
        )


class InputFileError(InputError):
    """An input file that cannot be used at all (missing, unreadable): ``path`` and ``problem``."""

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class MissionError(InputError):
    """A malformed mission or world file; ``field`` names the JSON field at fault."""

    def __init__(self, path: str, field: str, problem: str) -> None:
        self.path = path
        self.field = field
        self.problem = problem
        super().__init__(f"{path}: field {field!r}: {problem}")


class OptionError(InputError, ValueError):
    """An impossible option or combination of options (e.g. an engine that cannot answer a query).

    Also a ``ValueError`` (as lark's ``ConfigurationError``), so that code
    written against the standard library's convention catches it.
    """


class ChoiceError(OptionError):
    """``option`` was given ``value``, which is none of ``choices``."""

    def __init__(self, option: str, value: object, choices: Sequence[str]) -> None:
        self.option = option
        self.value = value
        self.choices = tuple(choices)
        super().__init__(f"{option} must be one of {', '.join(self.choices)}, not {value!r}")


class OptionRangeError(OptionError):
    """``option`` was given ``value`` outside what it allows (``expected``, e.g. "at least 1")."""

    def __init__(self, option: str, value: object, expected: str) -> None:
        self.option = option
        self.value = value
        self.expected = expected
        super().__init__(f"{option} must be {expected}, got {value!r}")


class UnknownOptionError(OptionError):
    """``owner`` (an engine, a function) was given options it does not declare."""

    def __init__(self, owner: str, unknown: Sequence[str], accepted: Sequence[str]) -> None:
        self.owner = owner
        self.unknown = tuple(unknown)
        self.accepted = tuple(accepted)
        names = ", ".join(repr(k) for k in self.unknown)
        plural = "options" if len(self.unknown) > 1 else "option"
        takes = f"its options: {', '.join(self.accepted)}" if self.accepted else "it takes none"
        super().__init__(f"{owner} has no {plural} {names}; {takes}")


class ModelError(GravitasError):
    """The model itself went wrong during exploration (e.g. a write outside a range).

    ``trace`` is the event sequence that led to the faulty step. ``part_of`` is set where a GTN task's own
    guard or effect went wrong (:meth:`gravitas_smt.gtn.semantics._Steps.fire`): ``(task, part, span within
    that part's text, problem)``, so that a loader can name the field of its file (:func:`gtn.load.in_file`).
    """

    part_of: tuple[str, str, Span | None, str] | None = None

    def __init__(self, message: str, span: Span | None = None, trace: tuple[str, ...] = ()) -> None:
        self.trace = tuple(trace)
        super().__init__(message, span)

    def retraced(self, trace: tuple[str, ...]) -> ModelError:
        """The same error (its type, message, span and ``part_of``) with ``trace`` as its trace: a caller that
        knows the run before the step that went wrong puts it in front (copying the rest by hand lost
        ``part_of``, so the file's field went unnamed).

        >>> e = ModelError("x = 3 is outside its range {0..2}")
        >>> e.part_of = ("t", "effect", None, "x = 3 is outside its range {0..2}")
        >>> f = e.retraced(("a", "t"))
        >>> f.trace, f.part_of[0], f.message
        (('a', 't'), 't', 'x = 3 is outside its range {0..2}')
        """
        out = type(self)(self.message, self.span, trace)
        out.part_of = self.part_of
        return out

    def render(self) -> str:
        base = GravitasError.render(self)
        if self.trace:
            return f"{base}\n    trace: <init -> {' -> '.join(self.trace)}>" if self.trace else base
        return base


class EncodingError(UnsupportedError):
    """Something the symbolic encoder cannot express exactly (it never approximates).

    Input the smt engine does not support (a function of an unbounded
    variable, a ``while`` loop without a static bound), not a bug: bad input,
    exit code 2, with the position of the construct; the explicit engine may
    still answer it.
    """

    def __init__(self, construct: str, span: Span | None = None, context: str = "") -> None:
        self.construct = construct
        InputError.__init__(self, f"unsupported by the smt engine: {construct}", span, context)


class SolverError(GravitasError):
    """A solver answered ``unknown`` or failed where an answer was required."""


class TimeLimitError(SolverError):
    """A time limit passed before there was anything to answer with: a GTN's own Python code still running when
    ``--timeout`` fell (:func:`gravitas_smt.gtn.load.load_gtn` with ``timeout=``); ``plan`` answers ``unknown``."""


class InternalError(GravitasError):
    """A broken internal invariant, e.g. a solver witness that does not replay."""


class PreconditionError(InternalError):
    """``function`` was called against its contract (``requirement``): a bug of the caller."""

    def __init__(self, function: str, requirement: str) -> None:
        self.function = function
        self.requirement = requirement
        super().__init__(f"{function}: {requirement}")
