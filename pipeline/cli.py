"""The ``ringside`` console script: one subcommand per pipeline stage (what dvc.yaml calls).

Each subcommand parses its options, reads its numbers from params.yaml, calls pure functions
and exits non-zero with a one-line reason on bad input.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console

from pipeline.repro import pin_numeric_threads

pin_numeric_threads()  # before any stage imports numpy

from rich.markup import escape  # noqa: E402

from pipeline.config import check_section, load_config  # noqa: E402
from pipeline.errors import RingsideError  # noqa: E402
from pipeline.progress import StageProgress  # noqa: E402

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Ringside: paired sparring captures to curated action tables and bouts.")
console = Console(stderr=True)
F = TypeVar("F", bound=Callable[..., Any])

ParamsOpt = Annotated[Path, typer.Option("--params", help="params.yaml to read")]
SchedulerOpt = Annotated[str | None, typer.Option(
    "--scheduler", help="a running Dask cluster, tcp://HOST:PORT (default: RINGSIDE_SCHEDULER, "
    "else data.backend with data.jobs workers)")]


def _executor(data: Any, scheduler: str | None) -> Any:
    """The executor of a command (pipeline/executor.py), saying where the work runs."""
    from pipeline.executor import open_executor

    return open_executor(data.backend, data.jobs, scheduler,
                         announce=lambda where: console.print(f"running {where}",
                                                              highlight=False))


def one_line_errors(func: F) -> F:
    """Turn bad input (RingsideError) and failed file operations (OSError) into one
    'error: ...' line and exit code 1; any other exception is a bug and keeps its traceback."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except RingsideError as exc:
            _error_line(str(exc))
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            _error_line(f"{where}{exc.strerror or exc}")

    return wrapper  # type: ignore[return-value]


def _error_line(message: str) -> None:
    # escape: a message's own brackets ("[x, y, z]") are text, not rich markup.
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code=1)


def _stage_progress(name: str, total: int,
                    unit: str = "takes") -> tuple[StageProgress, Callable[[str], None]]:
    """Progress over a stage's items (done, elapsed, time left) and the callback that advances it."""
    bar = StageProgress(name, total, unit, console=console)
    return bar, bar.advance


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
    scheduler: SchedulerOpt = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Parse every take's BVH files into frames/<take>.parquet (canonical joints, metres)."""
    from pipeline.ingest import discover_takes
    from pipeline.ingest import ingest as run_ingest

    cfg = load_config(params)
    if strict is None:
        strict = cfg.ingest.strict
    bar, advance = _stage_progress("ingest", len(discover_takes(raw)))
    with _executor(cfg.data, scheduler), bar:
        report = run_ingest(raw, out, skeletons=cfg.skeletons, strict=strict, progress=advance,
                            jobs=cfg.data.jobs)
    console.print(f"ingest: {report.takes_read} take(s), {report.frames} frame rows, "
                  f"{len(report.warnings)} warning(s), {len(report.failed)} failed")
    for failure in report.failed:
        console.print(f"[yellow]skipped[/] {failure['take']}: {failure['error']}",
                      highlight=False, soft_wrap=True)
    if report.takes_read == 0:
        raise RingsideError(f"{raw}: no take could be ingested")


@app.command()
@one_line_errors
def synth(
    out: Annotated[Path, typer.Option(help="folder to write the take folders into")] = Path("data/raw"),
    labels: Annotated[Path | None, typer.Option(help="folder for seed_labels.parquet")] = Path(
        "data/labels"),
    takes: Annotated[int | None, typer.Option(help="default: synth.takes")] = None,
    seconds: Annotated[float | None, typer.Option(help="default: synth.seconds")] = None,
    seed: Annotated[int | None, typer.Option(help="default: synth.seed")] = None,
    fps: Annotated[float | None, typer.Option(help="default: synth.fps")] = None,
    raw: Annotated[Path | None, typer.Option(
        help="the folder the pipeline ingests (data.raw): when it is not --out, no takes")] = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Generate seeded synthetic paired-sparring takes with their ground truth."""
    from pipeline.synth.generate import generate, switched_off

    if raw is not None and raw.resolve() != out.resolve():
        switched_off(out, labels, raw)
        console.print(f"synth: off (data.raw is {raw}); no synthetic takes, no seed labels")
        return

    config = load_config(params)
    cfg = dict(config.document["synth"])
    for key, value in (("takes", takes), ("seconds", seconds), ("seed", seed), ("fps", fps)):
        if value is not None:
            cfg[key] = value
    check_section("synth", cfg, f"{config.source} with the options")  # the same ranges
    bar, advance = _stage_progress("synth", int(cfg.get("takes", 0)))
    with bar:
        ids = generate(cfg, out, labels, progress=advance)
    console.print(f"synth: {len(ids)} take(s) of {cfg['seconds']} s at {cfg['fps']} fps in {out}")


@app.command()
@one_line_errors
def labels(
    labels_dir: Annotated[Path, typer.Option("--labels", help="annotation folder")] = Path(
        "data/labels"),
    init: Annotated[bool, typer.Option("--init", help="only create an empty store")] = False,
) -> None:
    """Export the annotation store's current state (over the seed labels) to labels.parquet."""
    import pandas as pd

    from pipeline.io import write_table
    from pipeline.label_store import LabelStore, export_labels
    from pipeline.schemas import SEED_LABELS_SCHEMA, table_from_frame

    path = labels_dir / "labels.sqlite"
    if init:
        console.print(f"labels: store ready at {LabelStore(path).path}")
        return
    if not path.exists() or path.stat().st_size == 0:
        # No edits yet: an empty file is the same bytes on any machine (SQLite opens it as a
        # new database), so the stage's record in dvc.lock is too.
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch(mode=0o600)  # the ground truth: its owner alone may write it
    store = LabelStore(path) if path.stat().st_size else None
    seeds_path = labels_dir / "seed_labels.parquet"
    seeds = pd.read_parquet(seeds_path) if seeds_path.exists() else None
    table = export_labels(store, seeds)
    write_table(table_from_frame(table, SEED_LABELS_SCHEMA), labels_dir / "labels.parquet")
    human = int((table["annotator"] != "seed").sum())
    console.print(f"labels: {len(table)} labelled ranges ({human} by people) -> "
                  f"{labels_dir / 'labels.parquet'}")


@app.command()
@one_line_errors
def label(
    take: Annotated[str, typer.Option(help="take id")],
    fighter: Annotated[str, typer.Option(help="A or B")],
    start: Annotated[float, typer.Option(help="range start, seconds")],
    end: Annotated[float, typer.Option(help="range end, seconds")],
    value: Annotated[str, typer.Option(help="the label")],
    annotator: Annotated[str, typer.Option(help="your name")],
    labels_dir: Annotated[Path, typer.Option("--labels", help="annotation folder")] = Path(
        "data/labels"),
    raw: Annotated[Path, typer.Option(help="take folders, to check the take id")] = Path("data/raw"),
) -> None:
    """Label one time range from the command line (what the annotation app saves)."""
    from pipeline.ingest import take_seconds
    from pipeline.label_store import Edit, LabelStore
    from pipeline.take import discover_takes, load_take

    known = {p.name for p in discover_takes(raw)}
    if take not in known:
        raise RingsideError(f"--take: {take!r} is not one of the takes in {raw} "
                         f"({', '.join(sorted(known)) or 'none'})")
    store = LabelStore(labels_dir / "labels.sqlite")
    result = store.save([Edit(take, fighter, start, end, "label", value)], annotator=annotator,
                        base_revision=store.revision(take),
                        take_seconds=take_seconds(load_take(raw / take)))
    console.print(f"label: saved, take {take} at revision {result.revision}")


@app.command()
@one_line_errors
def summary(
    raw: Annotated[Path | None, typer.Option(help="take folders (default: data.raw)")] = None,
    interim: Annotated[Path | None, typer.Option(help="interim folder (default: data.interim)")] = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Print what the last pipeline run built: takes, frames, failures, true actions."""
    import json

    import pandas as pd
    from rich.table import Table

    data_cfg = load_config(params).data
    raw = raw if raw is not None else Path(data_cfg.raw)
    interim = interim if interim is not None else Path(data_cfg.interim)

    report_path = interim / "ingest_report.json"
    if not report_path.exists():
        raise RingsideError(f"{report_path}: not there yet; run 'dvc repro' (or 'make run') first")
    report = json.loads(report_path.read_text())
    out = Console()
    out.print(f"[bold]takes[/] {report['takes_read']}  [bold]frame rows[/] {report['frames']}  "
              f"[bold]warnings[/] {len(report['warnings'])}  [bold]failed[/] {len(report['failed'])}")
    for failure in report["failed"]:
        out.print(f"  [yellow]failed[/] {failure['take']}: {failure['error']}", highlight=False)
    truths = sorted(raw.glob("*/truth.parquet"))
    if truths:
        truth = pd.concat([pd.read_parquet(p) for p in truths])
        responses = pd.concat([pd.read_parquet(p.with_name("truth_responses.parquet"))
                               for p in truths])
        table = Table(title=f"true actions in {len(truths)} synthetic take(s)")
        for col in ("category", "segments", "labels"):
            table.add_column(col)
        for category, g in truth.groupby("category"):
            table.add_row(str(category), str(len(g)), str(g["label"].nunique()))
        out.print(table)
        counts = responses["outcome"].value_counts().to_dict()
        out.print("true attack outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    actions_path = Path("data/curated/actions.parquet")
    if actions_path.exists():
        acts = pd.read_parquet(actions_path)
        sources = sorted(acts["label_source"].value_counts().items())
        out.print(f"[bold]actions[/] {len(acts)} in {acts['cluster_id'].nunique()} clusters "
                  f"({', '.join(f'{k} {v}' for k, v in sources)})")
    metrics_path = Path("data/curated/metrics.json")
    if metrics_path.exists():
        m = json.loads(metrics_path.read_text())
        if "note" in m:
            out.print(f"quality: {m['note']}", highlight=False)
        for name, v in sorted(m.get("by_seed_labels", {}).items()):
            out.print(f"  {name}: boundary F1 {v['boundary_f1']}, Hungarian {v['hungarian_accuracy']}, "
                      f"label accuracy {v['label_accuracy']}")
    table_path = Path("data/curated/offense_defense.parquet")
    if table_path.exists():
        od = pd.read_parquet(table_path)
        top = od[od["defense_label"] != "none"].sort_values("count", ascending=False).head(8)
        if top.empty:
            out.print("offense/defense: no answered attacks (no attacks and defenses labelled yet)")
        else:
            t = Table(title="offense/defense: most frequent answers")
            for col in ("attack", "defense", "count", "share", "median delay s", "success",
                        "best timing s"):
                t.add_column(col)
            for r in top.itertuples():
                best = (f"{r.best_delay_from_s:.2f}-{r.best_delay_to_s:.2f}"
                        if pd.notna(r.best_delay_from_s) else "-")
                t.add_row(r.attack_label, r.defense_label, str(r.count), f"{r.share:.0%}",
                          f"{r.delay_median_s:.3f}", f"{r.success_rate:.0%}", best)
            out.print(t)
    bouts_dir = Path("data/bouts")
    for summary_path in sorted(bouts_dir.glob("*/summary.json")):
        s = json.loads(summary_path.read_text())
        if s.get("played") is False:
            out.print(f"bout {summary_path.parent.name}: not played", highlight=False)
            continue
        out.print(f"bout {summary_path.parent.name}: {s['styles']['A']} vs {s['styles']['B']}, "
                  f"hits {s['hits']['A']}-{s['hits']['B']}, defenses {s['defenses']['A']}-"
                  f"{s['defenses']['B']}, mean distance {s['mean_distance_m']:.2f} m"
                  f"{_feet_text(s)} -> {summary_path.parent}/A.bvh, B.bvh, bout.html")
    exp_path = bouts_dir / "experiments.json"
    exp = json.loads(exp_path.read_text()) if exp_path.exists() else {}
    for name, c in exp.get("claims", {}).items():
        figures = ", ".join(f"{k} {v}" for k, v in c.items()
                            if k not in ("holds", "verdict"))
        out.print(f"experiment {name}: {'holds' if c['holds'] else 'does not hold'}: "
                  f"{c.get('verdict', '')} ({figures})", highlight=False, soft_wrap=True)
    if exp.get("played") is False:
        out.print("experiments: not played")
    out.print(f"frames: {interim / 'frames'}/<take>.parquet; actions: {actions_path}; "
              f"quality: {metrics_path}; delay plots: data/curated/plots/delays.html "
              f"(or `dvc plots show`); experiments: {bouts_dir / 'experiments.html'}")
    if actions_path.exists():
        from planner.bouts import unplayable

        missing = unplayable(actions_path.parent)
        if missing:  # what is missing and what to do, last so it is what the user sees
            out.print(f"[bold yellow]missing:[/] {missing}", highlight=False)


@app.command()
@one_line_errors
def features(
    interim: Annotated[Path, typer.Option(help="interim folder (frames/ in, features/ out)")] = Path(
        "data/interim"),
    scheduler: SchedulerOpt = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Per-frame kinematic and opponent-relative features of every take."""
    from pipeline.stages import run_features

    data = load_config(params).data
    jobs = data.jobs
    bar, advance = _stage_progress("features", len(list((interim / "frames").glob("*.parquet"))))
    with _executor(data, scheduler), bar:
        done = run_features(interim, advance, jobs=jobs)
    console.print(f"features: {len(done)} take(s) -> {interim / 'features'}")


@app.command()
@one_line_errors
def segment(
    interim: Annotated[Path, typer.Option(help="interim folder")] = Path("data/interim"),
    labels: Annotated[Path, typer.Option(help="annotation folder")] = Path("data/labels"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Automatic action boundaries, annotators' boundaries winning: segments.parquet."""
    from pipeline.stages import run_segment

    cfg = load_config(params).segment
    bar, advance = _stage_progress("segment", len(list((interim / "features").glob("*.parquet"))))
    with bar:
        segs = run_segment(interim, labels, cfg, advance)
    human = int((segs["boundary_source"] == "human").sum())
    console.print(f"segment: {len(segs)} segments ({human} human boundaries) -> "
                  f"{interim / 'segments.parquet'}")


@app.command()
@one_line_errors
def cluster(
    interim: Annotated[Path, typer.Option(help="interim folder")] = Path("data/interim"),
    labels: Annotated[Path, typer.Option(help="annotation folder")] = Path("data/labels"),
    out: Annotated[Path, typer.Option(help="curated folder")] = Path("data/curated"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Cluster segments into action classes, spread labels: curated/actions.parquet."""
    from pipeline.stages import run_cluster, suggester_of

    cfg = load_config(params)
    with console.status("training the label suggester on the synthetic repertoire"):
        suggester = suggester_of(cfg)
    with console.status("clustering segments"):
        actions = run_cluster(interim, labels, out, cfg.cluster, cfg.taxonomy, suggester)
    counts = actions["label_source"].value_counts().to_dict()
    console.print(f"cluster: {len(actions)} actions in {actions['cluster_id'].nunique()} clusters; "
                  + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))


@app.command()
@one_line_errors
def interactions(
    interim: Annotated[Path, typer.Option(help="interim folder (frames)")] = Path("data/interim"),
    curated: Annotated[Path, typer.Option(help="curated folder")] = Path("data/curated"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Attack -> response pairing, outcomes, the offense/defense table and delay plots."""
    from pipeline.stages import run_interactions

    cfg = load_config(params).interactions
    n = len(list((interim / "frames").glob("*.parquet")))
    bar, advance = _stage_progress("interactions", n)
    with bar:
        responses, table = run_interactions(interim, curated, cfg, advance)
    answered = int(responses["defense_label"].notna().sum())
    console.print(f"interactions: {len(responses)} attacks, {answered} "
                  f"answered -> {curated / 'offense_defense.parquet'}, plots in {curated / 'plots'}")


@app.command()
@one_line_errors
def graph(
    interim: Annotated[Path, typer.Option(help="interim folder (features)")] = Path("data/interim"),
    curated: Annotated[Path, typer.Option(help="curated folder")] = Path("data/curated"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Frame-level motion graph and the action-level state machine: action_graph.parquet."""
    from planner.stage import run_graph

    cfg = load_config(params).graph
    with console.status("building the motion graph"):
        report = run_graph(interim, curated, cfg)
    for fighter, r in report.items():
        console.print(f"graph {fighter}: {r['frames']} frames, {r['transitions']} transitions, "
                      f"{r['component_share']:.1%} in the largest component, "
                      f"{r['actions_in_graph']}/{r['actions']} actions, {r['label_pairs']} label pairs")


@app.command()
@one_line_errors
def metrics(
    raw: Annotated[Path, typer.Option(help="take folders (truth.parquet)")] = Path("data/raw"),
    interim: Annotated[Path, typer.Option(help="interim folder")] = Path("data/interim"),
    curated: Annotated[Path, typer.Option(help="curated folder")] = Path("data/curated"),
    labels: Annotated[Path, typer.Option(help="annotation folder")] = Path("data/labels"),
    out: Annotated[Path, typer.Option(help="metrics file")] = Path("data/curated/metrics.json"),
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Segmentation and labelling quality against the synthetic truth (DVC metrics)."""
    from pipeline.stages import run_metrics

    with console.status("measuring against the truth"):
        result = run_metrics(raw, interim, curated, labels, load_config(params), out)
    if "current_labels" in result:
        m = result["current_labels"]
        console.print(f"metrics: boundary F1 {m['boundary_f1']}, Hungarian {m['hungarian_accuracy']}, "
                      f"label accuracy {m['label_accuracy']} -> {out}")
    else:
        console.print(f"metrics: {result['note']}")


@app.command()
@one_line_errors
def bout(
    a: Annotated[str, typer.Option("--a", help="fighter A's style (params.yaml planner.styles)")],
    b: Annotated[str, typer.Option("--b", help="fighter B's style")],
    seconds: Annotated[float, typer.Option(help="length of the bout")] = 30.0,
    seed: Annotated[int, typer.Option(help="the bout's seed (strike outcomes, start distance)")] = 0,
    search: Annotated[str, typer.Option(help="alphabeta or minimax")] = "alphabeta",
    engine: Annotated[str, typer.Option(help="compiled or reference (the same bout)")] = "compiled",
    tables: Annotated[Path, typer.Option("--tables", help="curated tables")] = Path("data/curated"),
    raw: Annotated[Path, typer.Option(help="source take folders (for the BVH clips)")] = Path(
        "data/raw"),
    out: Annotated[Path, typer.Option(help="bout folder to write")] = Path("data/bouts/bout"),
    html: Annotated[bool, typer.Option("--html", help="also write bout.html")] = False,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Plan one bout and write bout.parquet, A.bvh, B.bvh, summary.json (and bout.html)."""
    from planner.bouts import BoutSpec, play, unplayable, write_bout, write_unplayed

    config = load_config(params)
    if seed < 0:
        raise RingsideError(f"--seed: expected a whole number >= 0, got {seed}")
    if not 0 < seconds <= 3600:
        raise RingsideError(f"--seconds: expected seconds > 0 and at most 3600, got {seconds:g}")
    if out.exists() and not out.is_dir():
        raise RingsideError(f"--out: {out} is a file; expected a bout folder to write into")
    for option, name in (("--a", a), ("--b", b)):
        if name not in config.planner.styles:
            raise RingsideError(f"{option}: unknown style {name!r}; {config.source} "
                                f"planner.styles has {', '.join(config.planner.styles)}")
    cfg = config.document["planner"]
    reason = unplayable(tables)
    if reason:
        write_unplayed(out, reason, raw, html)
        console.print(f"bout {out.name}: not played: {reason}", highlight=False, soft_wrap=True)
        return
    bar = StageProgress(f"bout {out.name}", math.ceil(seconds), "s planned", console=console)
    with bar:
        result = play(BoutSpec(out.name, a, b, seconds, seed), tables, cfg, search, engine,
                      lambda t: bar.reach(int(t)))
    with console.status("stitching the motion"):
        summary = write_bout(result, out, raw, tables, config.graph.blend_s, html,
                             skeletons=config.skeletons, feet=config.export.feet)
    console.print(f"bout {a} vs {b}: hits A {summary['hits']['A']} B {summary['hits']['B']}, "
                  f"defenses A {summary['defenses']['A']} B {summary['defenses']['B']}, "
                  f"mean distance {summary['mean_distance_m']:.2f} m{_feet_text(summary)}, "
                  f"{summary['decisions']} decisions, {summary['nodes']} nodes in "
                  f"{summary['search_s']:.2f} s -> {out}")


def _feet_text(summary: dict) -> str:
    """", toes on the floor p95 A 0.19 B 0.16 m/s (sources 0.33, 0.40)" from a summary."""
    feet = summary.get("feet") or {}
    if not all(f in feet for f in "AB"):
        return ""
    bout = " ".join(f"{f} {feet[f]['bout']['contact_speed_p95']:.2f}" for f in "AB")
    src = ", ".join(f"{feet[f]['source']['contact_speed_p95']:.2f}" for f in "AB")
    return f", toes on the floor p95 {bout} m/s (sources {src})"


@app.command()
@one_line_errors
def bouts(
    tables: Annotated[Path, typer.Option("--tables", help="curated tables")] = Path("data/curated"),
    raw: Annotated[Path, typer.Option(help="source take folders")] = Path("data/raw"),
    out: Annotated[Path, typer.Option(help="folder of bout folders")] = Path("data/bouts"),
    scheduler: SchedulerOpt = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """The bouts listed under bouts.list in params.yaml, each into its own folder."""
    from pipeline.executor import map_jobs
    from planner.bouts import bout_specs

    config = load_config(params)
    doc = config.document
    ids = [spec.bout_id for spec in bout_specs(doc)]
    bar, advance = _stage_progress("bouts", len(ids), "bouts")
    jobs = [(tables, raw, out, _one_bout(doc, bout_id)) for bout_id in ids]
    report: dict[str, Any] = {}
    with _executor(config.data, scheduler), bar:
        for part in map_jobs(_run_bouts_job, jobs, names=ids, progress=advance):
            report.update(part)  # type: ignore[arg-type]
    for bout_id, s in report.items():
        if s.get("played") is False:
            console.print(f"{bout_id}: not played: {s['reason']}", highlight=False, soft_wrap=True)
            continue
        console.print(f"{bout_id}: {s['styles']['A']} vs {s['styles']['B']}, hits "
                      f"{s['hits']['A']}-{s['hits']['B']}, mean distance {s['mean_distance_m']:.2f} m")


def _one_bout(doc: Any, bout_id: str) -> dict[str, Any]:
    """params with ``bouts.list`` cut down to one bout (one job of `ringside bouts`)."""
    bouts = dict(doc["bouts"])
    bouts["list"] = {bout_id: bouts["list"][bout_id]}
    return {**doc, "bouts": bouts}


def _run_bouts_job(job: tuple[Path, Path, Path, dict[str, Any]]) -> dict[str, Any]:
    from planner.bouts import run_bouts

    return run_bouts(*job)


@app.command()
@one_line_errors
def experiments(
    tables: Annotated[Path, typer.Option("--tables", help="curated tables")] = Path("data/curated"),
    out: Annotated[Path, typer.Option(help="where experiments.json and .html go")] = Path(
        "data/bouts"),
    bouts_per_matchup: Annotated[int | None, typer.Option(
        "--bouts", help="default: experiments.bouts")] = None,
    engine: Annotated[str, typer.Option(help="compiled or reference (the same bouts)")] = "compiled",
    scheduler: SchedulerOpt = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """The paper's experiments: seeded bouts per matchup, the six claims checked."""
    from planner.bouts import (
        experiment_jobs,
        experiments_frame,
        run_experiments,
        unplayable,
        unplayed_experiments,
        write_experiments,
    )

    config = load_config(params)
    doc = config.document
    if bouts_per_matchup is not None:
        doc = {**doc, "experiments": {**doc["experiments"], "bouts": bouts_per_matchup}}
        check_section("experiments", doc["experiments"], f"{config.source} with --bouts")
    reason = unplayable(tables)
    if reason:
        write_experiments(unplayed_experiments(reason, doc), out)
        console.print(f"experiments: not played: {reason}", highlight=False, soft_wrap=True)
        return
    total = len(experiment_jobs(tables, doc, engine)[0])
    jobs = int(doc["data"]["jobs"])
    bar, advance = _stage_progress("experiments", total, "bouts")
    with _executor(config.data, scheduler), bar:
        report = run_experiments(tables, doc, jobs, advance, engine,
                                 raw=Path(doc["data"]["raw"]))
    write_experiments(report, out)
    frame = experiments_frame(report)
    console.print(frame[["label", "hits_mean", "defenses_mean", "counters_mean",
                         "first_outhits_share", "first_outhits_ci",
                         "mean_distance_m"]].to_string(index=False))
    for name, c in report["claims"].items():
        figures = ", ".join(f"{k} {v}" for k, v in c.items() if k not in ("holds", "verdict"))
        console.print(f"{name}: {'holds' if c['holds'] else 'does not hold'}: {c['verdict']} "
                      f"({figures})", highlight=False, soft_wrap=True)
    console.print(f"-> {out / 'experiments.json'}, {out / 'experiments.html'}")


@app.command()
@one_line_errors
def crowd(
    tables: Annotated[Path, typer.Option("--tables", help="curated tables")] = Path("data/curated"),
    raw: Annotated[Path, typer.Option(help="source take folders (for the BVH clips)")] = Path(
        "data/raw"),
    fighters: Annotated[int | None, typer.Option(help="how many (even); default: crowd.scene")] = None,
    arena: Annotated[tuple[float, float] | None, typer.Option(
        help="width and depth in metres, e.g. --arena 24 24; default: crowd.scene")] = None,
    styles: Annotated[str | None, typer.Option(
        help="style mix, names with weights: long:2,short:1; default: crowd.scene")] = None,
    seconds: Annotated[float | None, typer.Option(help="length of the scene")] = None,
    seed: Annotated[int | None, typer.Option(help="placement, pairing and every bout's seed")] = None,
    show: Annotated[int | None, typer.Option(help="the pair crowd.html shows in 3-D")] = None,
    out: Annotated[Path, typer.Option(help="folder to write")] = Path("data/crowd"),
    scheduler: SchedulerOpt = None,
    params: ParamsOpt = Path("params.yaml"),
) -> None:
    """Plan a crowd: N fighters in pairs, each pair in its own area of a W x D arena."""
    from planner.bouts import unplayable
    from planner.crowd import CrowdSpec, parse_mix
    from planner.crowd import check_spec as check_crowd
    from planner.crowd_scene import run_crowd, write_crowd, write_unplayed_crowd

    config = load_config(params)
    cc, scene = config.crowd, config.crowd.scene
    spec = CrowdSpec(
        fighters=scene.fighters if fighters is None else fighters,
        arena=tuple(scene.arena_m if arena is None else arena),  # type: ignore[arg-type]
        mix=parse_mix(scene.styles if styles is None else styles, list(config.planner.styles)),
        seconds=scene.seconds if seconds is None else seconds,
        seed=scene.seed if seed is None else seed, clearance_m=cc.clearance_m,
        area_m=cc.area_m, attempts=cc.attempts)
    check_crowd(spec)
    show_pair = scene.show_pair if show is None else show
    if not 0 <= show_pair < spec.fighters // 2:
        raise RingsideError(f"--show: expected a pair number 0-{spec.fighters // 2 - 1}, "
                            f"found {show_pair}")
    if out.exists() and not out.is_dir():
        raise RingsideError(f"--out: {out} is a file; expected a folder to write into")
    reason = unplayable(tables)
    if reason:
        write_unplayed_crowd(out, reason)
        console.print(f"crowd: not played: {reason}", highlight=False, soft_wrap=True)
        return
    bar, advance = _stage_progress("crowd", spec.fighters // 2, "pairs")
    with _executor(config.data, scheduler) as ex:
        where = {"backend": ex.backend, "workers": ex.workers}
        with bar:
            result = run_crowd(spec, tables, raw, config.document, advance)
    with console.status("writing the crowd"):
        summary = write_crowd(result, out, show_pair, clearance_m=cc.clearance_m, extra=where)
    console.print(f"crowd: {summary['fighters']} fighters in {summary['pairs']} pairs, "
                  f"{summary['hits']} hits, {summary['defenses']} defenses, pairs at least "
                  f"{summary['closest_between_pairs_m']:.2f} m apart; planned in "
                  f"{summary['wall_s']:.1f} s ({summary['search_ms_per_boxer_frame']:.2f} ms of "
                  f"search per boxer-frame) -> {out}/crowd.parquet, fighters/, crowd.html")


def main() -> None:  # pragma: no cover - entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
