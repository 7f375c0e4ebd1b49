"""What the studies share: vehicle colours and labels, the command line, CSV and figure output."""

from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import sys
from typing import Iterable, Sequence

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from handling import load_vehicle  # noqa: E402
from handling.report.figures import save_figure  # noqa: E402
from handling.report.palette import vehicle_colour, vehicle_style  # noqa: E402

VEHICLES = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]
TRACKED = ["6rwtv", "8rwtv", "10rwtv"]
SKID = ["sswv", "6rwtv", "8rwtv", "10rwtv"]

LABELS = {"aswv": "ASWV", "sswv": "SSWV", "6rwtv": "6RWTV", "8rwtv": "8RWTV", "10rwtv": "10RWTV",
          "aswv_12_10.7_9.4": "ASWV, E = 12/10.7/9.4"}
#: one colour and line style per vehicle, everywhere: the package's palette (handling.report.palette)
COLOURS = {**{name: vehicle_colour(label) for name, label in LABELS.items() if name in VEHICLES},
           "aswv_12_10.7_9.4": "#17becf"}
STYLES = {**{name: vehicle_style(label) for name, label in LABELS.items() if name in VEHICLES}, "aswv_12_10.7_9.4": "-."}


def thesis(name):
    """The shipped vehicle ``name`` as the thesis models it: without its powertrain and steering
    lock (:meth:`handling.vehicle.Vehicle.as_thesis`). The studies reproduce the thesis's
    claims, which are about that model."""
    return load_vehicle(name).as_thesis()


def steering_axis_label(vehicle: str) -> str:
    return "steer angle δ [deg]" if vehicle == "aswv" else "steering input σ = ΔV/V̄ [-]"


def parse(description: str, argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", required=True, type=pathlib.Path, help="folder for the CSV and PNG files")
    parser.add_argument("--quick", action="store_true", help="reduced grid (for CI)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def progress(items, what: str):
    """``items`` with a progress bar on stderr (tqdm, as the sweeps have; shown on a terminal only)."""
    from tqdm import tqdm

    items = list(items)
    return tqdm(items, desc=what, total=len(items), disable=None, file=sys.stderr, leave=False)


def study_main(run, description: str, argv=None) -> int:
    """The command line of a study module: ``--out DIR [--quick]``, then ``run(out, quick)``."""
    args = parse(description, argv)
    run(args.out, args.quick)
    return 0


def write_csv(path: pathlib.Path, columns: Sequence[str], rows: Iterable[dict]) -> int:
    """Write rows (dicts) with exactly the given columns; returns the number of rows."""
    count = 0
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="raise")
        writer.writeheader()
        for row in rows:
            writer.writerow({key: _clean(row.get(key)) for key in columns})
            count += 1
    return count


def _clean(value):
    if isinstance(value, float) and value != value:
        return ""
    return "" if value is None else value


def write_summary(out: pathlib.Path, study: str, summary: dict) -> None:
    """The study's key numbers as JSON, read by :mod:`analysis.findings`."""
    (out / f"{study}_summary.json").write_text(json.dumps(summary, indent=2, default=float))


def figure(rows: int = 1, cols: int = 1, size=(7.0, 4.5)):
    fig, axes = plt.subplots(rows, cols, figsize=(size[0] * cols, size[1] * rows), squeeze=False)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    return fig, axes


def save(fig, path: pathlib.Path) -> None:
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def trend(xs: Sequence[float], ys: Sequence[float]) -> float:
    """Least-squares slope of ys against xs (NaN for fewer than two points)."""
    pairs = [(x, y) for x, y in zip(xs, ys) if y == y]
    if len(pairs) < 2:
        return float("nan")
    n = len(pairs)
    mx = sum(p[0] for p in pairs) / n
    my = sum(p[1] for p in pairs) / n
    sxx = sum((p[0] - mx) ** 2 for p in pairs)
    return sum((p[0] - mx) * (p[1] - my) for p in pairs) / sxx if sxx else float("nan")
