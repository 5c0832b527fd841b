"""The project's user-facing error: bad input, a bad parameter, a failed quality gate.

Its message names the file or parameter and what is wrong; the `kedro run` and `depth-denoise`
commands print it as one line (the traceback goes to the log file, or to the terminal with
`--verbose`), while any other exception keeps its traceback: it is a bug to report.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input, a bad parameter or a failed gate: the message says which and what is wrong."""


class StageInputError(InputError):
    """An input that a pipeline stage makes is missing or was made from something else; `stage`
    names that stage (`split`, `augment`, `train`, `dataset`), so that the Kedro edge can say
    which to rerun while the library names only the stores and files."""

    def __init__(self, message: str, stage: str) -> None:
        super().__init__(message)
        self.stage = stage


class FramesFailed(InputError):
    """Some frames of a batch failed (each named in the message) while the others were written."""


#: what the commands print as one line
USER_ERRORS = (InputError, FileNotFoundError)
