"""Result folders written whole: checked before any work, filled in a temporary folder, moved into place.

A run's folder (``--out``) either holds one complete result or is left as it was: :func:`check_out`
refuses, before the run, a path that is a file, a folder that holds something other than an earlier
result, or a place where no folder can be made; :func:`result_folder` gives a temporary folder beside
the target and, when the block ends without an error, replaces the target with it (an earlier result
is removed whole, never mixed with the new one); on an error the temporary folder is removed and the
target is untouched.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

#: The file that marks a folder as an earlier result (which a new run may replace).
RESULT_MARKER = "metrics.json"


def check_out(path: str | os.PathLike[str]) -> Path:
    """Raise :class:`InputError` unless ``path`` can receive a result; return it as a ``Path``.

    Accepted: a path that does not exist yet (its nearest existing parent writable), an empty
    folder, or a folder holding an earlier result (``metrics.json``).

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> (d / "notes.txt").write_text("mine")
    4
    >>> check_out(d / "notes.txt")
    Traceback (most recent call last):
    ...
    pfslam.errors.InputError: --out ... is a file, not a folder
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file, not a folder")
    if out.is_dir():
        entries = list(out.iterdir())
        if entries and not (out / RESULT_MARKER).exists():
            raise InputError(f"--out {out} holds {len(entries)} entries and no earlier result ({RESULT_MARKER}); "
                             "give a new or empty folder")  # fmt: skip
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: cannot write in {parent}")
    return out


@contextmanager
def result_folder(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary folder beside ``path`` that replaces ``path`` whole when the block succeeds.

    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "run"
    >>> with result_folder(out) as tmp:
    ...     _ = (tmp / "metrics.json").write_text("{}")
    >>> sorted(p.name for p in out.iterdir())
    ['metrics.json']
    """
    out = check_out(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        os.replace(out, old / out.name)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
