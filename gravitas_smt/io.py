"""Reading JSON inputs within limits, and writing output files atomically.

:func:`read_json` is the one reader of every JSON input (mission, world, plan,
run and campaign files): a file over :data:`MAX_JSON_BYTES`, nested deeper
than :data:`MAX_JSON_DEPTH`, not UTF-8 (a byte-order mark is allowed, as in
models), not JSON, or holding a number too long to convert, is a
:class:`~gravitas_smt.errors.MissionError` on the field ``<file>``, never a
Python exception. The limits are far above any real input (a 200-area
mission is about 30 KB and 4 levels deep) and are checked before the decoder
runs, so that a hostile file costs neither time nor the recursion stack.
:func:`atomic_write` writes through a temporary file and a rename: a reader
never sees a half-written file.
"""

from __future__ import annotations

import errno
import json
import os
import re
import tempfile
from pathlib import Path
from typing import Any

from .errors import MissionError

#: largest JSON input read, in bytes
MAX_JSON_BYTES = 64 * 1024 * 1024
#: deepest nesting of JSON arrays and objects accepted
MAX_JSON_DEPTH = 64


def read_json(path: str | os.PathLike) -> Any:
    """The decoded JSON document in the file at ``path``, within the limits above.

    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("wb", suffix=".json", delete=False) as f:
    ...     _ = f.write(b"\\xef\\xbb\\xbf" + b"[" * 100 + b"]" * 100)
    >>> read_json(f.name)
    Traceback (most recent call last):
    ...
    gravitas_smt.errors.MissionError: ...: field '<file>': nested deeper than 64 levels (the limit for JSON inputs)
    """
    p = Path(path)
    source = str(path)
    try:
        if not p.is_file():
            what = "a folder" if p.is_dir() else "not a regular file" if p.exists() else "no such file"
            raise MissionError(source, "<file>", f"cannot read: {what}")
        size = p.stat().st_size
        if size > MAX_JSON_BYTES:
            raise MissionError(
                source, "<file>", f"{size:,} bytes, over the limit of {MAX_JSON_BYTES:,} for JSON inputs"
            )
        data = p.read_bytes()
    except OSError as exc:
        raise MissionError(source, "<file>", f"cannot read: {exc.strerror or exc}") from None
    return parse_json(data, source)


def parse_json(data: bytes | str, source: str = "<json>") -> Any:
    """Decode JSON text or bytes (UTF-8, a BOM allowed) within :data:`MAX_JSON_DEPTH`."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise MissionError(source, "<file>", f"not UTF-8 text (byte {exc.start})") from None
    else:
        text = data.removeprefix("\ufeff")
    depth = _nesting(text)
    if depth > MAX_JSON_DEPTH:
        raise MissionError(
            source, "<file>", f"nested deeper than {MAX_JSON_DEPTH} levels (the limit for JSON inputs)"
        )
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionError(
            source, "<file>", f"not JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except (ValueError, RecursionError) as exc:  # e.g. an integer of more than 4,300 digits
        raise MissionError(source, "<file>", f"not usable JSON: {exc}") from None


_STRUCTURE = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]')


def _nesting(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` outside strings (a bound, for broken text too)."""
    depth = deepest = 0
    for m in _STRUCTURE.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
        elif c in "]}":
            depth -= 1
    return deepest


def atomic_write(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    A symbolic link is written through (its target replaced, the link kept), as ``open`` would;
    a folder is refused, and a failure to make the folder or the temporary file is an
    ``OSError`` naming ``path``, the name the user gave, not the temporary file's. An existing
    file that is not a regular one (``/dev/null``, ``/dev/stdout``, a FIFO) is written into, as
    ``open`` would: a rename would replace the device node itself (run as root, ``--out /dev/full``
    left a regular file there) and a FIFO's reader would never see the data.
    """
    target = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    if target.exists() and not target.is_file() and not target.is_dir():  # a device or a FIFO, through links too
        try:
            with open(path, mode) as fh:  # the name given: /dev/stdout's link leads to no real path
                fh.write(data)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        return
    if target.is_symlink():  # os.replace would put a file where the link was
        target = Path(os.path.realpath(target))
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "a folder, not a file", str(path))
    make_folder(target.parent, path)
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, mode) as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_writable(path: str | os.PathLike) -> None:
    """Raise the ``OSError`` :func:`atomic_write` would (naming ``path``) where it certainly cannot write ``path``: a
    folder there, a file where a folder of the path should be, or a nearest existing folder not writable. Commands
    call it before their work, so that a long run is not lost to its ``--out`` (a device or a full disk still
    fails at the write, with nothing written)."""
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "a folder, not a file", str(path))
    parent = target.parent
    while not parent.exists() and parent != parent.parent:  # where atomic_write's make_folder would start
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, f"{parent} is a file, not a folder", str(path))
    if target.exists() and not target.is_file():
        return  # a device or a FIFO: written into as open would
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, f"{parent} is not a writable folder", str(path))


def make_folder(folder: Path, named: str | os.PathLike) -> None:
    """``folder`` and its parents made where missing, for writing ``named`` (the name the user gave, which an
    error names): a file where a folder of the path should be is ``NotADirectoryError`` naming that file
    (``mkdir`` alone says "File exists")."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        blocker = next(p for p in (folder, *folder.parents) if p.exists())
        raise NotADirectoryError(errno.ENOTDIR, f"{blocker} is a file, not a folder", str(named)) from None
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(named)) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    atomic_write(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")
