"""The shared progress bar: description, bar, done/total, elapsed; silent when disabled."""

from __future__ import annotations

import io

from rich.console import Console

from gazeintent.progress import progress_bar


def test_progress_bar_shows_counts_and_can_be_silenced() -> None:
    buffer = io.StringIO()
    console = Console(file=buffer, force_terminal=True, width=100)
    with progress_bar(console=console) as progress:
        task = progress.add_task("simulating", total=4)
        progress.advance(task, 4)
    assert "simulating" in buffer.getvalue() and "4/4" in buffer.getvalue()
    quiet = io.StringIO()
    with progress_bar(console=Console(file=quiet, force_terminal=True), disable=True) as progress:
        progress.advance(progress.add_task("x", total=1))
    assert quiet.getvalue() == ""
