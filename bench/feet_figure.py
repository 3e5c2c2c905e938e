"""A picture of a bout's feet, locked against unlocked: ``python -m bench.feet_figure``.

Plays the first bout of ``bouts.list`` on the default tables, stitches fighter A with and
without foot locking, and draws the left toe over ``--seconds``: its horizontal speed, its
height and its path on the floor seen from above, with the source's contacts shaded. Writes
the plotly page to ``--html`` (default: a temporary file) and a screenshot of it, taken in
Debian's chromium by Playwright, to ``--png`` (default docs/feet.png).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import yaml

from pipeline.contacts import horizontal_speed, runs

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"


def feet_figure(seconds: float = 8.0, start: float = 4.0):  # -> plotly Figure
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from planner.bouts import bout_specs, play
    from planner.export import bout_feet_m, stitch_bout

    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    spec = bout_specs(params)[0]
    data = ROOT / "data"
    bout = play(spec, data / "curated", params["planner"])
    feet = params["export"]["feet"]
    made = {lock: stitch_bout(bout, data / "raw", data / "curated",
                              float(params["graph"]["blend_s"]),
                              feet={**feet, "lock": lock})["A"] for lock in (False, True)}
    dt = made[True].motion.frame_time
    frames = np.arange(int(start / dt), int((start + seconds) / dt))
    t = frames * dt
    fig = make_subplots(rows=2, cols=2, column_widths=[0.62, 0.38],
                        specs=[[{}, {"rowspan": 2}], [{}, None]],
                        subplot_titles=("left toe: horizontal speed (m/s)",
                                        "left toe seen from above (m)", "left toe: height (m)"),
                        figure=go.Figure(layout={"template": "plotly_white"}))
    style = {False: ("stitched, feet free", "#9e9e9e"), True: ("feet locked", "#d62728")}
    for lock, m in made.items():
        toe = bout_feet_m(m.motion, m.stitched, m.sources, m.clips)[:, 1]
        name, colour = style[lock]
        line = {"color": colour, "width": 2.5 if lock else 1.5}
        fig.add_scatter(x=t, y=horizontal_speed(toe, dt)[frames], name=name, line=line,
                        row=1, col=1)
        fig.add_scatter(x=t, y=toe[frames, 1], name=name, line=line, showlegend=False,
                        row=2, col=1)
        fig.add_scatter(x=toe[frames, 0], y=toe[frames, 2], name=name, mode="lines+markers",
                        marker={"size": 3}, line=line, showlegend=False, row=1, col=2)
    contact = made[True].stitched.contacts[frames, 0]
    for a, b in runs(contact):
        for row in (1, 2):
            fig.add_vrect(x0=t[a], x1=t[b - 1], fillcolor="#1f77b4", opacity=0.12,
                          line_width=0, row=row, col=1)
    fig.add_hline(y=feet["floor_m"], line_dash="dot", line_color="#555", row=2, col=1)
    fig.update_yaxes(scaleanchor="x2", row=1, col=2)
    fig.update_xaxes(title_text="bout time (s); blue: the source has the foot planted",
                     row=2, col=1)
    fig.update_layout(width=1300, height=720, margin={"t": 90, "l": 50, "r": 20, "b": 50},
                      title=f"{spec.bout_id}, fighter A ({spec.a}), {start:g}-{start + seconds:g}"
                      " s: planted feet stay planted",
                      legend={"orientation": "h", "x": 0.55, "y": 1.13})
    return fig


def screenshot(html: Path, png: Path) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM,
                                     args=["--headless", "--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1320, "height": 740})
        page.goto(html.resolve().as_uri())
        page.wait_for_selector(".main-svg")
        page.screenshot(path=str(png))
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--html", type=Path)
    parser.add_argument("--png", type=Path, default=ROOT / "docs" / "feet.png")
    parser.add_argument("--start", type=float, default=4.0)
    parser.add_argument("--seconds", type=float, default=8.0)
    args = parser.parse_args()
    fig = feet_figure(args.seconds, args.start)
    with tempfile.TemporaryDirectory() as tmp:
        html = args.html or Path(tmp) / "feet.html"
        fig.write_html(html, include_plotlyjs=True)
        screenshot(html, args.png)
    print(f"written {args.png}" + (f" and {args.html}" if args.html else ""))


if __name__ == "__main__":
    main()
