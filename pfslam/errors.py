"""The one exception of bad input: what a user can fix, as opposed to a bug in pfslam.

Readers, validators and the command-line options raise :class:`InputError` with a message that
names the file (and the scan, line or field) and what is wrong; ``pfslam`` prints it as one line,
``pfslam: error: <message>``, and exits with status 2 (``--debug`` shows the traceback). Every
other exception is a bug and keeps its traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input or usage: a file that cannot be read as a log, an option out of range.

    A subclass of ``ValueError``, so ``except ValueError`` keeps catching what the readers raised
    before.

    >>> isinstance(InputError("x.bag: no /scan topic"), ValueError)
    True
    """
