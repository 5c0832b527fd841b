"""The project's commands for `kedro` (Kedro loads them from `<package>.cli`, a name it fixes):
`kedro run` with short errors, a user-facing error (`errors.USER_ERRORS`) printed as one line
naming the node, its traceback in logs/last_error.log (`--verbose` shows it). The
`depth-denoise` command is `commands.py`."""

from __future__ import annotations

import logging
import traceback
from pathlib import Path
from typing import Any

import click
from kedro.framework.cli.project import run as kedro_run

from depth_denoise.entry import exit_without_collecting
from depth_denoise.errors import user_error
from depth_denoise.hooks import failed_node

ERROR_LOG = Path("logs") / "last_error.log"


@click.group(name="depth_denoise")
def cli() -> None:
    """Project commands."""


def run_with_short_errors(verbose: bool, **kwargs: Any) -> Any:
    """`kedro run`; a user-facing error (`errors.user_error`, however Kedro wrapped it) becomes
    one line and exit code 2."""
    exit_without_collecting()
    try:
        return kedro_run.callback(**kwargs)
    except Exception as raised:
        error = user_error(raised)
        if verbose or error is None:
            raise
        ERROR_LOG.parent.mkdir(exist_ok=True)
        ERROR_LOG.write_text(traceback.format_exc())
        logging.shutdown()
        node = failed_node()
        where = f"node {node}: " if node else ""
        raise click.ClickException(f"{where}{error}\n(full traceback in {ERROR_LOG}, or run with --verbose)") from None


cli.add_command(click.Command(
    "run", callback=run_with_short_errors, help=kedro_run.help, short_help=kedro_run.short_help,
    params=[*kedro_run.params, click.Option(["--verbose"], is_flag=True,
                                            help="show the full traceback of an error")],
))
