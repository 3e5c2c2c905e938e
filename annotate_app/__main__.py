"""``python -m annotate_app serve`` (what `make app` runs) and ``python -m annotate_app user NAME``.

``serve`` refuses, in one line and before any server starts, to expose the app to the network
without a users file; ``user`` adds or replaces an annotator's password in that file.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from annotate_app.access import (
    ADDRESS_ENV,
    DEFAULT_ADDRESS,
    USERS_ENV,
    AccessError,
    Users,
    check_serving,
)

cli = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="The Ringside annotation app.")
APP = Path(__file__).resolve().parent / "app.py"


@cli.command()
def serve(
    address: Annotated[str, typer.Option(envvar=ADDRESS_ENV, help=(
        "address to serve on; anything but 127.0.0.1/localhost exposes the app and needs "
        f"{USERS_ENV}"))] = DEFAULT_ADDRESS,
    port: Annotated[int, typer.Option(help="port")] = 8501,
) -> None:
    """Run the app with Streamlit, on 127.0.0.1 unless told otherwise."""
    try:
        check_serving(address)
    except AccessError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    streamlit = [sys.executable, "-m", "streamlit", "run", str(APP), "--server.headless", "true",
                 "--browser.gatherUsageStats", "false", "--server.address", address,
                 "--server.port", str(port)]
    os.execv(sys.executable, streamlit)


@cli.command()
def user(
    name: Annotated[str, typer.Argument(help="the annotator's name, as the store records it")],
    users: Annotated[Path, typer.Option(envvar=USERS_ENV, help="the users file")] = Path(
        ".streamlit/ringside-users"),
) -> None:
    """Add an annotator (or change their password) in the users file."""
    password = typer.prompt(f"password for {name}", hide_input=True, confirmation_prompt=True)
    try:
        users.parent.mkdir(parents=True, exist_ok=True)
        Users(users, create=True).add(name, password)
    except AccessError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"{name} can log in; serve with {USERS_ENV}={users} make app "
               f"APP_ADDRESS=0.0.0.0")


if __name__ == "__main__":
    cli()
