"""One look for every progress bar of gazeintent (simulating, training, evaluating)."""

from __future__ import annotations

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

__all__ = ["progress_bar"]


def progress_bar(
    *, console: Console | None = None, disable: bool = False, transient: bool = False
) -> Progress:
    """A rich progress bar: the task's description, the bar, done/total, elapsed time.

    :param console: where to draw (None: rich's default console; the CLI passes stderr so stdout stays JSON).
    :param disable: draw nothing (e.g. under ``--json``).
    :param transient: erase the bar when done.
    """
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=disable,
        transient=transient,
    )
