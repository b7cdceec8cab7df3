"""``gazeintent plugins``: what plugins were found, by role, and which distribution provides each."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from gazeintent.plugin_host import PluginError, PluginHost
from gazeintent.roles import ROLES

__all__ = ["plugins", "register"]


def plugins(
    as_json: Annotated[
        bool, typer.Option("--json", help='Print {"gaze": {name: distribution}, "predictor": {...}, ...}.')
    ] = False,
) -> None:
    """List the plugins found (built-ins and the entry-point group ``gazeintent``), by role."""
    try:
        host = PluginHost()
    except PluginError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    if as_json:
        typer.echo(json.dumps(host.listing()))
        return
    table = Table(title="gazeintent plugins")
    for column in ("role", "name", "distribution", "description"):
        table.add_column(column)
    for role in ROLES:
        for name, info in host.available(role).items():
            table.add_row(role, name, info.distribution, info.summary)
    Console().print(table)


def register(app: typer.Typer, bench: typer.Typer) -> None:
    """Add ``plugins`` to the app."""
    app.command("plugins")(plugins)
