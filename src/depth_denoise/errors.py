"""The project's user-facing error: bad input, a bad parameter, a failed quality gate.

Its message names the file or parameter and what is wrong; the `kedro run` and `depth-denoise`
commands print it as one line (the traceback goes to the log file, or to the terminal with
`--verbose`), while any other exception keeps its traceback: it is a bug to report.
"""

from __future__ import annotations

import errno


class InputError(ValueError):
    """Bad input, a bad parameter or a failed gate: the message says which and what is wrong."""


class StageInputError(InputError):
    """An input that a pipeline stage makes is missing or was made from something else; `stage`
    names that stage (`split`, `augment`, `train`, `dataset`), so that the Kedro edge can say
    which to rerun while the library names only the stores and files."""

    def __init__(self, message: str, stage: str) -> None:
        super().__init__(message)
        self.stage = stage


class CaptureError(RuntimeError):
    """A camera is missing, lost or misconfigured; the message says which and what to do."""


class FramesFailed(InputError):
    """Some frames of a batch failed (each named in the message) while the others were written."""


#: what the commands print as one line
USER_ERRORS = (InputError, FileNotFoundError, CaptureError)


def user_error(error: BaseException) -> BaseException | None:
    """The user-facing error behind `error`, following what raised it (`__cause__`,
    `__context__`: Kedro wraps a dataset's errors in its own): a `USER_ERRORS` instance, or an
    `OSError` about a path (read-only, permissions) or a full disk as one `InputError` naming the
    path (or, where the system names none, the first line of the outermost error: Kedro's names
    the dataset and its file); None when there is none (a bug, whose traceback is for a report)."""
    outer, seen = str(error).splitlines()[0] if str(error) else type(error).__name__, set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, USER_ERRORS):
            return error
        if isinstance(error, OSError) and (error.filename or error.errno in (errno.ENOSPC, errno.EDQUOT)):
            where = error.filename or outer.rstrip(".")
            return InputError(f"{where}: {error.strerror or error}")
        error = error.__cause__ or error.__context__
    return None
