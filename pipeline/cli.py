"""The ``ringside`` console script: one subcommand per pipeline stage (what dvc.yaml calls).

Each subcommand parses its options, reads its numbers from params.yaml, calls pure functions
and exits non-zero with a one-line reason on bad input.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from pipeline.params import load_params, section

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Ringside: paired sparring captures to curated action tables and bouts.")
console = Console(stderr=True)
F = TypeVar("F", bound=Callable[..., Any])

ParamsOpt = Annotated[Path, typer.Option("--params", help="params.yaml to read")]


def one_line_errors(func: F) -> F:
    """Turn the project's ValueError subclasses into 'error: ...' and exit code 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except (ValueError, OSError) as exc:
            console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(code=1) from None

    return wrapper  # type: ignore[return-value]


def progress_bar() -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("{task.fields[item]}"), TimeElapsedColumn(), console=console,
                    transient=not sys.stderr.isatty())


@app.command()
@one_line_errors
def compose(
    a: Annotated[Path, typer.Option("--a", help="BVH of fighter A")],
    b: Annotated[Path, typer.Option("--b", help="BVH of fighter B")],
    out: Annotated[Path, typer.Option("--out", help="take folder to write, e.g. data/raw/<take>")],
    distance: Annotated[float, typer.Option(help="pelvis distance at the first frame, metres")] = 2.0,
    units: Annotated[str, typer.Option(help="auto, m, cm, mm or inch")] = "auto",
) -> None:
    """Build a paired take from two single-performer files, placed facing each other."""
    from pipeline.compose import compose as compose_take

    path = compose_take(a, b, out, distance=distance, units=units)
    console.print(f"wrote {path}")


@app.command()
@one_line_errors
def ingest(
    raw: Annotated[Path, typer.Option(help="folder of take folders")] = Path("data/raw"),
    out: Annotated[Path, typer.Option(help="interim folder")] = Path("data/interim"),
    strict: Annotated[bool | None, typer.Option(
        "--strict/--no-strict", help="fail on the first bad take (default: ingest.strict)")] = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Parse every take's BVH files into frames/<take>.parquet (canonical joints, metres)."""
    from pipeline.ingest import discover_takes
    from pipeline.ingest import ingest as run_ingest

    p = load_params(params if params.exists() else None)
    skeletons = section(p, "skeletons")
    if strict is None:
        strict = bool(section(p, "ingest").get("strict", False))
    total = len(discover_takes(raw))
    with progress_bar() as bar:
        task = bar.add_task("ingest", total=total, item="")
        report = run_ingest(raw, out, skeletons=skeletons, strict=strict,
                            progress=lambda name: bar.update(task, advance=1, item=name))
    console.print(f"ingest: {report.takes_read} take(s), {report.frames} frame rows, "
                  f"{len(report.warnings)} warning(s), {len(report.failed)} failed")
    for failure in report.failed:
        console.print(f"[yellow]skipped[/] {failure['take']}: {failure['error']}",
                      highlight=False, soft_wrap=True)
    if report.takes_read == 0:
        raise ValueError(f"{raw}: no take could be ingested")


def main() -> None:  # pragma: no cover - entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
