"""GTNs from files: a declarative JSON/TOML file (``gravitas-gtn/1``), or a Python file or module.

The declarative format is documented in ``docs/gtn-format.md``; every field is checked and a
bad one is a :class:`GtnFileError` naming the file and the field (guards, effects and amounts
are CSP# text, parsed by the project's front end, so their errors carry line and column).

A Python target ``path/to/file.py:name`` or ``package.module:name`` (``:name`` defaults to
``mission``) names a :class:`~gravitas_smt.gtn.model.GTN`, or a callable that returns one when
called without arguments, or with the arguments of ``name(ARGS)`` (``pipeline.py:pipeline(8, 0)``:
Python literals only, read by :func:`ast.literal_eval`, so a family's generator is usable at any
size from the command line). Loading a Python file *runs it*: it is code, trusted exactly as
much as any script the user runs; only an explicit file or module argument is ever loaded.

``load_gtn(target, timeout=T)`` loads under a time limit, so that ``plan --timeout`` covers the GTN's own
code too (a generator at a large size, a slow module): in the main thread a timer interrupts that code at
its next Python step with an exception that ``except Exception`` does not catch, and a load that returns
after the limit (its code swallowed even that, or it ran in another thread, where no timer is set) is
refused alike; either way a :class:`~gravitas_smt.errors.TimeLimitError`, and nothing of the load is kept.
A long call into C code (a solver, ``sum`` over a huge range) is interrupted only when it returns.

>>> import json, tempfile, os
>>> doc = {"format": "gravitas-gtn/1", "root": "main",
...        "tasks": [{"name": "a", "reward": 2}, {"name": "main", "subtasks": ["a"]}]}
>>> with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
...     json.dump(doc, f)
>>> g = load_gtn(f.name); os.unlink(f.name)
>>> sorted(g.tasks), g.root
(['a', 'main'], 'main')
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import os
import re
import signal
import sys
import threading
import time
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import GravitasError, InputError, ModelError, TimeLimitError
from ..lang.decl import VarDecl
from .build import block, expr, make_gtn, make_task
from .currency import ARITY, Conversion
from .model import GTN, PartError, Resource

FORMAT = "gravitas-gtn/1"
_MODULE = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*$")
#: ``NAME(ARGS)`` in a Python target
_CALL = re.compile(r"^\s*([A-Za-z_]\w*)\s*\((.*)\)\s*$", re.S)
#: a JSON text that names the GTN format (any version), parseable or not
_SAYS_GTN = re.compile(r'"format"\s*:\s*"gravitas-gtn/')


class GtnFileError(InputError):
    """A malformed GTN file or target; ``field`` names the entry at fault."""

    def __init__(self, path: str, field: str | None, problem: str, context: str = "") -> None:
        self.path = path
        self.field = field
        self.problem = problem
        super().__init__(f"{path}: {field}: {problem}" if field else f"{path}: {problem}", context=context)

    @classmethod
    def of(cls, path: str, field: str | None, exc: InputError) -> GtnFileError:
        """``exc`` (raised on the text of ``field``) as an error of the file; its line:column is the text's."""
        at = f"{exc.span.line}:{exc.span.column}: " if exc.span else ""
        return cls(path, field, at + exc.message, exc.context)


def _split(target: str) -> tuple[str, str, str]:
    """``(path, ":", NAME)`` of ``FILE:NAME``, or ``(target, "", "")`` where ``target`` is itself a file: a path
    with a colon in it (``runs/10:30.toml``) is the file it names, not ``runs/10`` and ``30.toml``."""
    if ":" in target and target.endswith((".json", ".toml", ".py")) and Path(target).is_file():
        return target, "", ""
    return target.partition(":")


def is_declarative(target: str) -> bool:
    """True when ``target`` is a gravitas-gtn/1 file (JSON or TOML), whose errors name its fields."""
    path, sep, _ = _split(target)
    return not sep and path.endswith((".json", ".toml"))


def is_gtn_target(target: str) -> bool:
    """True when ``target`` names a GTN (a ``.py``/``.toml`` file, ``x:attr``, or a gravitas-gtn JSON)."""
    path, _, attr = _split(target)
    if attr or path.endswith((".py", ".toml")):
        return True
    if path.endswith(".json") and Path(path).is_file():
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, ValueError):
            return False
        from .. import io as gio
        from ..errors import MissionError

        try:
            data = gio.parse_json(text, path)
        except MissionError:  # broken JSON that says it is a GTN: the GTN loader names the file and the error
            return _SAYS_GTN.search(text) is not None
        fmt = data.get("format") if isinstance(data, dict) else None
        return isinstance(fmt, str) and fmt.startswith(FORMAT.split("/")[0] + "/")
    return False


def load_gtn(target: str | os.PathLike, timeout: float | None = None) -> GTN:
    """The GTN named by ``target`` (see the module docstring; a ``pathlib.Path`` of a file too), loaded within
    ``timeout`` seconds (None or ``inf``: no limit; past it a :class:`~gravitas_smt.errors.TimeLimitError`; NaN, 0 or
    below: an OptionError). A target that is neither a string nor a path is an OptionError."""
    from ..errors import OptionError
    from ..options import time_limit

    if isinstance(target, os.PathLike):  # Path("g.toml") had been "TypeError: argument of type 'PosixPath' ..."
        target = os.fspath(target)
    if not isinstance(target, str):
        raise OptionError(f"a GTN target is a string (FILE.py[:NAME], MODULE:NAME, FILE.json, FILE.toml) or a path, "
                          f"got {target!r}")
    timeout = time_limit("timeout", timeout)
    if timeout is None:
        return _load(target)
    t0 = time.monotonic()
    try:
        with _alarm(timeout):
            gtn = _load(target)
    except _Expired:
        gtn = None
    if gtn is None or time.monotonic() - t0 >= timeout:
        raise TimeLimitError(f"time limit of {timeout:g} s reached while loading the GTN {target} (its code was "
                             "still running): no plan")
    return gtn


def _load(target: str) -> GTN:
    path, sep, attr = _split(target)
    if path.endswith((".json", ".toml")) and not sep:
        return _declarative(path)
    return _python(path, attr or "mission", target)


class _Expired(BaseException):
    """The load's time is up: raised inside the GTN's own code by :func:`_alarm`'s timer. Not an ``Exception``, so
    the code's own ``except Exception`` (and the loader's) lets it through."""


@contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    """Within the block, :class:`_Expired` is raised once ``seconds`` have passed (a ``SIGALRM`` timer: in the main
    thread only, elsewhere nothing is set). A timer someone else had set is put back, less the time spent here."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def ring(signum, frame):
        raise _Expired

    old = signal.signal(signal.SIGALRM, ring)
    t0 = time.monotonic()
    before, interval = signal.setitimer(signal.ITIMER_REAL, max(seconds, 1e-6))
    try:
        yield
    finally:
        try:
            signal.setitimer(signal.ITIMER_REAL, 0)
        finally:
            signal.signal(signal.SIGALRM, old)
            if before:  # the earlier timer, as if this one had not been
                signal.setitimer(signal.ITIMER_REAL, max(before - (time.monotonic() - t0), 1e-6), interval)


# ---------------------------------------------------------------- Python
def _python(path: str, attr: str, target: str) -> GTN:
    if path.endswith(".py") or "/" in path:
        p = Path(path)
        if not p.is_file():
            raise GtnFileError(path, "<file>", "no such Python file")
        name = "gravitas_gtn_" + re.sub(r"\W", "_", str(p.resolve()))
        spec = importlib.util.spec_from_file_location(name, p)
        if spec is None or spec.loader is None:
            raise GtnFileError(path, "<file>", "cannot be loaded as a Python module")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # dataclasses need their module registered while they are built
        try:
            spec.loader.exec_module(mod)
        except _Expired:  # the time limit (load_gtn's timeout): nothing of the file is kept
            sys.modules.pop(name, None)
            raise
        except InputError as exc:  # a GTN built when the file runs: the file names it
            del sys.modules[name]
            raise _in_python(path, "<file>", exc) from None
        except (Exception, SystemExit) as exc:
            del sys.modules[name]
            raise GtnFileError(path, "<file>", f"running it failed: {_failure(exc)}") from None
    else:
        if not _MODULE.match(path):
            raise GtnFileError(target, "<target>", "expected FILE.py[:NAME], MODULE:NAME, FILE.json or FILE.toml")
        try:
            mod = importlib.import_module(path)
        except ImportError as exc:
            raise GtnFileError(path, "<module>", f"cannot import: {exc}") from None
        except InputError as exc:
            raise _in_python(path, "<module>", exc) from None
        except (Exception, SystemExit) as exc:
            raise GtnFileError(path, "<module>", f"importing it failed: {_failure(exc)}") from None
    attr, args = _call(path, attr)
    if not hasattr(mod, attr):
        raise GtnFileError(path, attr, "no such attribute in the module")
    obj = getattr(mod, attr)
    if args is not None and (isinstance(obj, GTN) or not callable(obj)):
        raise GtnFileError(path, attr, f"is {_a(type(obj).__name__)}, not a function: it takes no arguments")
    if callable(obj) and not isinstance(obj, GTN):
        try:
            obj = obj(*(args or ()))
        except InputError as exc:
            raise _in_python(path, attr, exc) from None
        except (Exception, SystemExit) as exc:
            raise GtnFileError(path, attr, f"calling it failed: {_failure(exc)}") from None
    if not isinstance(obj, GTN):
        raise GtnFileError(path, attr, f"is {_a(type(obj).__name__)}, not a GTN (nor a function returning one)")
    return obj


def _a(noun: str) -> str:
    """``noun`` with its article: ``an int``, ``a str``."""
    return f"{'an' if noun[:1].lower() in 'aeiou' else 'a'} {noun}"


def _failure(exc: BaseException) -> str:
    """How running a Python GTN's code failed: its exception, or the exit it asked for (``sys.exit(3)`` is a
    :class:`SystemExit`, which would end ``gravitas`` with the file's own exit code and no word of why).

    >>> _failure(SystemExit(3)), _failure(ValueError("bad"))
    ('it called sys.exit(3)', 'ValueError: bad')
    """
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({'' if exc.code is None else repr(exc.code)})"
    return f"{type(exc).__name__}: {exc}"


def _in_python(path: str, field: str, exc: InputError) -> GtnFileError:
    """``exc``, raised while a Python file or function built its GTN, naming the file and the function (and, for
    a name a task's text reads, the task and the part: ``g.py: mission: task a: guard: 1:1: undeclared name x``)."""
    if isinstance(exc, PartError):
        at = f"{exc.at.line}:{exc.at.column}: " if exc.at else ""
        where = f"task {exc.task}: {exc.part}" if exc.task is not None else exc.part
        return GtnFileError(path, field, f"{where}: {at}{exc.problem}", exc.context)
    return GtnFileError.of(path, field, exc)


def _call(path: str, attr: str) -> tuple[str, tuple | None]:
    """``NAME`` or ``NAME(ARGS)`` -> (NAME, the arguments or None); ARGS are Python literals, never code."""
    m = _CALL.match(attr)
    if m is None:
        if "(" in attr or ")" in attr:
            raise GtnFileError(path, attr, "expected NAME or NAME(ARGS), its brackets closed")
        return attr, None
    try:
        args = ast.literal_eval(f"({m.group(2)},)") if m.group(2).strip() else ()
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        if _has_keyword(m.group(2)):
            raise GtnFileError(path, attr, "a keyword argument is refused: the arguments are positional Python "
                                           "literals (pipeline(8, 0))") from None
        raise GtnFileError(path, attr, "the arguments must be Python literals (numbers, strings, lists, ...)") from None
    return m.group(1), args


def _has_keyword(args: str) -> bool:
    """True when ``f(args)`` parses as a call with a keyword argument (never evaluated)."""
    try:
        call = ast.parse(f"f({args})", mode="eval").body
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        return False
    return isinstance(call, ast.Call) and bool(call.keywords)


# ---------------------------------------------------------------- declarative
def _declarative(path: str) -> GTN:
    """The GTN in a JSON or TOML file, read within :mod:`gravitas_smt.io`'s limits for JSON inputs (its size,
    its nesting, its integers' digits): every broken file is a :class:`GtnFileError` naming it, never a traceback."""
    from .. import io as gio
    from ..errors import MissionError

    try:
        data = _toml(path) if path.endswith(".toml") else gio.read_json(path)
    except MissionError as exc:
        raise GtnFileError(path, "<file>", exc.problem) from None
    return gtn_from_dict(data, path)


def _toml(path: str) -> Any:
    """The TOML document at ``path`` under the JSON inputs' limits (:data:`~gravitas_smt.io.MAX_JSON_BYTES`,
    :data:`~gravitas_smt.io.MAX_JSON_DEPTH`)."""
    from .. import io as gio

    p = Path(path)
    try:
        if not p.is_file():
            what = "a folder" if p.is_dir() else "not a regular file" if p.exists() else "no such file"
            raise GtnFileError(path, "<file>", f"cannot read: {what}")
        size = p.stat().st_size
        if size > gio.MAX_JSON_BYTES:
            raise GtnFileError(path, "<file>", f"{size:,} bytes, over the limit of {gio.MAX_JSON_BYTES:,} for inputs")
        text = p.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise GtnFileError(path, "<file>", f"cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise GtnFileError(path, "<file>", f"not UTF-8 text (byte {exc.start})") from None
    if gio._nesting(text) > gio.MAX_JSON_DEPTH:  # a bound: brackets in '...' strings count too
        raise GtnFileError(path, "<file>", f"nested deeper than {gio.MAX_JSON_DEPTH} levels (the limit for inputs)")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GtnFileError(path, "<file>", f"not TOML: {exc}") from None
    except (ValueError, RecursionError) as exc:  # e.g. an integer of more than 4,300 digits
        raise GtnFileError(path, "<file>", f"not usable TOML: {exc}") from None


_TOP = {"format", "name", "root", "variables", "consts", "resources", "tasks", "goals", "critical", "goal",
        "objective"}
_TASK = {"name", "guard", "effect", "subtasks", "ordered", "event", "consumes", "produces", "reward"}


def _need(cond: bool, path: str, field: str, problem: str) -> None:
    if not cond:
        raise GtnFileError(path, field, problem)


def _int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def gtn_from_dict(data: Any, path: str = "<gtn>") -> GTN:
    """A GTN from the parsed ``gravitas-gtn/1`` document ``data`` (see docs/gtn-format.md)."""
    _need(isinstance(data, dict), path, "<document>", "expected an object/table at the top")
    read_as = f"this file is read as a GTN, which says format = {FORMAT!r}"
    _need("format" in data, path, "format", f"required field is missing ({read_as})")
    _need(data["format"] == FORMAT, path, "format",
          f"expected {FORMAT!r}, got {data['format']!r} (this file is read as a GTN)")
    extra = set(data) - _TOP
    _need(not extra, path, ", ".join(sorted(extra)), "unknown field")
    _need(isinstance(data.get("root"), str), path, "root", "required: the name of the root task")
    _need(isinstance(data.get("name", ""), str), path, "name", "a string")
    _need(isinstance(data.get("objective", "Lambda"), str), path, "objective", "the name of a variable")
    variables = []
    for i, v in enumerate(data.get("variables", [])):
        f = f"variables[{i}]"
        _need(isinstance(v, dict) and isinstance(v.get("name"), str), path, f, "needs a name")
        _name(v["name"], path, f"{f}.name")
        unknown = set(v) - {"name", "init", "lo", "hi"}
        _need(not unknown, path, f"{f}.{', '.join(sorted(unknown))}", "unknown field")
        init = v.get("init", 0)
        if isinstance(init, list):
            _need(init and all(_int(x) for x in init), path, f"{f}.init", "a list of integers")
            shape, vals = (len(init),), tuple(init)
        else:
            _need(_int(init), path, f"{f}.init", "an integer or a list of integers")
            shape, vals = (), (init,)
        lo, hi = v.get("lo"), v.get("hi")
        _need(lo is None or _int(lo), path, f"{f}.lo", "an integer")
        _need(hi is None or _int(hi), path, f"{f}.hi", "an integer")
        _need(lo is None or hi is None or lo <= hi, path, f"{f}.hi", f"{hi} is below lo = {lo}: an empty range")
        for x in vals:
            _need((lo is None or lo <= x) and (hi is None or x <= hi), path, f"{f}.init",
                  f"{x} lies outside the range {lo if lo is not None else '-inf'}..{hi if hi is not None else 'inf'}")
        variables.append(VarDecl(v["name"], vals, shape=shape, lo=lo, hi=hi))
    consts = data.get("consts", {})
    _need(isinstance(consts, dict), path, "consts", "an object of name -> integer or nested lists")
    for k in consts:
        _name(k, path, f"consts.{k}")
    consts = {k: _table(c, path, f"consts.{k}") for k, c in consts.items()}
    resources = []
    for i, r in enumerate(data.get("resources", [])):
        f = f"resources[{i}]"
        _need(isinstance(r, dict) and isinstance(r.get("name"), str), path, f, "needs a name")
        _name(r["name"], path, f"{f}.name")
        unknown = set(r) - {"name", "initial", "conversion"}
        _need(not unknown, path, f"{f}.{', '.join(sorted(unknown))}", "unknown field")
        _need(_int(r.get("initial")), path, f"{f}.initial", "required: an integer launch amount")
        for j, q in enumerate(resources):
            _need(q.name != r["name"], path, f"{f}.name",
                  f"{r['name']!r} is declared twice (resources[{j}] too): one entry per resource")
        for j, v in enumerate(variables):
            _need(v.name != r["name"] or v.init == (r["initial"],), path, f"variables[{j}].init",
                  f"{v.init[0] if len(v.init) == 1 else list(v.init)}, but resource {r['name']!r} launches with "
                  f"{r['initial']}: a resource's variable starts at its launch amount (and is declared for you)")
        conv = r.get("conversion", {"kind": "power", "params": [1.0, 1.0]})
        _need(isinstance(conv, dict) and conv.get("kind") in ARITY and conv.get("kind") != "custom", path,
              f"{f}.conversion.kind", f"one of {', '.join(k for k in ARITY if k != 'custom')}")
        unknown = set(conv) - {"kind", "params"}
        _need(not unknown, path, f"{f}.conversion.{', '.join(sorted(unknown))}", "unknown field")
        params = conv.get("params", [])
        _need(isinstance(params, list) and all(isinstance(x, int | float) and not isinstance(x, bool)
                                                for x in params), path, f"{f}.conversion.params", "a list of numbers")
        try:
            conversion = Conversion(conv["kind"], tuple(float(x) for x in params))
        except InputError as exc:
            raise GtnFileError.of(path, f"{f}.conversion.params", exc) from None
        resources.append(Resource(r["name"], r["initial"], conversion))
    tasks = []
    raw_tasks = data.get("tasks")
    _need(isinstance(raw_tasks, list) and raw_tasks, path, "tasks", "required: a non-empty list of tasks")
    for i, t in enumerate(raw_tasks):
        f = f"tasks[{i}]"
        _need(isinstance(t, dict) and isinstance(t.get("name"), str), path, f, "needs a name")
        unknown = set(t) - _TASK
        _need(not unknown, path, f"{f}.{', '.join(sorted(unknown))}", "unknown field")
        for key in ("guard", "effect"):
            _need(isinstance(t.get(key, ""), str), path, f"{f}.{key}", "CSP# text")
        subs = t.get("subtasks", [])
        _need(isinstance(subs, list) and all(isinstance(s, str) for s in subs), path, f"{f}.subtasks",
              "a list of task names")
        _need(isinstance(t.get("ordered", False), bool), path, f"{f}.ordered", "true or false")
        _need(isinstance(t.get("event", ""), str), path, f"{f}.event", "an event label (a string)")
        for key in ("consumes", "produces"):
            amounts = t.get(key, {})
            _need(isinstance(amounts, dict) and all(_int(a) or isinstance(a, str) for a in amounts.values()),
                  path, f"{f}.{key}", "an object of resource -> integer or CSP# expression")
        reward = t.get("reward", 0)
        _need(_int(reward) or isinstance(reward, str), path, f"{f}.reward", "an integer or a CSP# expression")
        for key in ("consumes", "produces"):  # a negative amount would turn one into the other, unseen
            for r, a in t.get(key, {}).items():
                _need(not _int(a) or a >= 0, path, f"{f}.{key}.{r}",
                      f"{a} is negative: an amount is at least 0 (write the opposite as "
                      f"{'produces' if key == 'consumes' else 'consumes'})")
        amounts = {key: {r: _csp(expr, a, path, f"{f}.{key}.{r}") for r, a in t.get(key, {}).items()}
                   for key in ("consumes", "produces")}
        guard = _csp(expr, t.get("guard") or "true", path, f"{f}.guard")
        effect = _csp(block, t.get("effect", ""), path, f"{f}.effect")
        reward = reward if _int(reward) else _csp(expr, reward, path, f"{f}.reward")
        try:  # the task's own checks (its event label): the field is the task's
            tasks.append(make_task(t["name"], guard, effect, subs, ordered=t.get("ordered", False),
                                   event=t.get("event"), consumes=amounts["consumes"],
                                   produces=amounts["produces"], reward=reward))
        except InputError as exc:
            field = f"{f}.event" if "event" in t and "event label" in exc.message else f
            raise GtnFileError.of(path, field, exc) from None
    goals = data.get("goals", {})
    _need(isinstance(goals, dict) and all(isinstance(g, str) for g in goals.values()), path, "goals",
          "an object of name -> CSP# condition")
    critical = data.get("critical", [])
    _need(isinstance(critical, list) and all(isinstance(c, str) for c in critical), path, "critical",
          "a list of goal names")
    for k in goals:
        _name(k, path, f"goals.{k}")
    goals = {k: _csp(expr, g, path, f"goals.{k}") for k, g in goals.items()}
    goal = data.get("goal", "true")
    _need(isinstance(goal, str), path, "goal", "a CSP# condition")
    objective = data.get("objective", "Lambda")
    declared = [v.name for v in variables]
    _need(objective == "Lambda" or objective in declared, path, "objective",
          f"{objective!r} is not among the variables ({', '.join(declared) or 'none'}): the default objective "
          "Lambda is declared for you, any other must be declared under variables (a misspelt one would "
          "otherwise be a new variable that only the rewards and costs change)")
    try:  # the GTN's own checks (sub-tasks, root, resources, critical goals) name the task at fault
        return make_gtn(tasks, data["root"], variables, consts=consts, resources=resources,
                        goal=_csp(expr, goal, path, "goal"), critical=critical, goals=goals,
                        objective=objective, name=data.get("name", Path(path).stem))
    except GtnFileError:
        raise
    except PartError as exc:  # a name a task's guard, effect, amount or reward reads: that field of the file
        raise in_file(path, [t.name for t in tasks], exc) from None
    except InputError as exc:
        raise GtnFileError.of(path, None, exc) from None


def in_file(path: str, tasks: list[str], exc: GravitasError) -> GravitasError:
    """``exc``, met in a part of a GTN read from the gravitas-gtn/1 file ``path`` whose tasks are ``tasks`` in
    the file's order, as an error of that field: ``FILE: tasks[0].effect: 1:9: score = -3 is outside ...``
    (a :class:`~gravitas_smt.gtn.model.PartError`, or a :class:`ModelError` with ``part_of``); ``exc`` itself
    when it names no part."""
    if isinstance(exc, PartError):
        task, part, at, problem = exc.task, exc.part, exc.at, exc.problem
    elif isinstance(exc, ModelError) and exc.part_of is not None:
        task, part, at, problem = exc.part_of
    else:
        return exc
    if task is not None and task not in tasks:
        return exc
    field = part if task is None else f"tasks[{tasks.index(task)}].{part}"
    problem = (f"{at.line}:{at.column}: " if at else "") + problem
    if isinstance(exc, ModelError):
        return type(exc)(f"{path}: {field}: {problem}", None, exc.trace)
    return GtnFileError(path, field, problem, exc.context)


def _name(name: str, path: str, field: str) -> None:
    """A declared name (variable, constant, goal) must be a CSP# identifier: ASCII letters, digits and ``_``,
    not a CSP# keyword (it is written into the model's text as it is)."""
    from .to_csp import _IDENT, KEYWORDS

    _need(bool(_IDENT.match(name)), path, field,
          f"{name!r} is not a CSP# identifier (ASCII letters, digits and _, not starting with a digit)")
    _need(name not in KEYWORDS, path, field, f"{name!r} is a CSP# keyword")


def _csp(parse, text: Any, path: str, field: str):
    """``parse(text)`` (CSP# text -> expression or block), its error naming ``field`` of the file."""
    try:
        return parse(text)
    except InputError as exc:
        raise GtnFileError.of(path, field, exc) from None


def _table(c: Any, path: str, field: str):
    if _int(c):
        return c
    if isinstance(c, list) and c:
        rows = tuple(_table(x, path, field) for x in c)
        if len({_shape(r) for r in rows}) > 1:
            raise GtnFileError(path, field, "a ragged table: its rows must have the same shape")
        return rows
    raise GtnFileError(path, field, "an integer or a non-empty (nested) list of integers")


def _shape(t) -> tuple[int, ...]:
    return (len(t), *_shape(t[0])) if isinstance(t, tuple) else ()
