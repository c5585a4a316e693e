"""Compare two training runs' learning curves at matched iterations.

For checking that a retrain from the YAML recipe reproduces a committed run: for each
window of ``window`` iterations that both curves cover, the mean of each chosen column
in either run and their difference.

    python -m multigait_control.training.compare runs/walk/curve.csv runs/walk_repro/curve.csv
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

#: Columns compared by default: tracking, energy, survival and the exploration noise.
COLUMNS = ("metrics_vel_error", "metrics_cot", "mean_episode_length", "episode_fall_rate", "action_std",
           "mean_reward")


def read_curve(path: Path) -> dict[int, dict[str, float]]:
    """curve.csv as {iteration: {column: value}}; empty cells are NaN; a repeated
    iteration (a resume that re-logged it) keeps its last row."""
    out: dict[int, dict[str, float]] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            it = int(float(row["iteration"]))
            out[it] = {k: (float(v) if v not in ("", None) else math.nan) for k, v in row.items() if k != "iteration"}
    return out


def _mean(values: list[float]) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return sum(vals) / len(vals) if vals else math.nan


def compare_curves(a: dict[int, dict[str, float]], b: dict[int, dict[str, float]], window: int = 100,
                   columns: tuple[str, ...] = COLUMNS) -> list[dict]:
    """Windows [start, start + window) of the iterations present in both curves, each
    as {"start", "end", "n", <column>: (mean in a, mean in b)}; windows with no shared
    iteration are left out."""
    windows: dict[int, list[int]] = {}
    for i in sorted(set(a) & set(b)):
        windows.setdefault(i // window * window, []).append(i)
    rows = []
    for start, its in windows.items():
        row = {"start": start, "end": start + window, "n": len(its)}
        for c in columns:
            row[c] = (_mean([a[i].get(c, math.nan) for i in its]), _mean([b[i].get(c, math.nan) for i in its]))
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("reference", type=Path, help="curve.csv of the committed run")
    ap.add_argument("candidate", type=Path, help="curve.csv of the retrain")
    ap.add_argument("--window", type=int, default=100, help="iterations per row")
    ap.add_argument("--columns", nargs="+", default=list(COLUMNS))
    args = ap.parse_args(argv)
    for p in (args.reference, args.candidate):
        if not p.is_file():
            ap.error(f"{p}: no such curve file")
    rows = compare_curves(read_curve(args.reference), read_curve(args.candidate), args.window, tuple(args.columns))
    if not rows:
        print("the two curves share no iteration")
        return 1
    print("iterations   " + "  ".join(f"{c:>28}" for c in args.columns))
    for r in rows:
        cells = "  ".join(f"{r[c][0]:9.3f} {r[c][1]:9.3f} ({r[c][1] - r[c][0]:+7.3f})" for c in args.columns)
        print(f"{r['start']:5d}-{r['end'] - 1:<5d} {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
