"""Tables 6 and 7 beside the paper's, and Figs. 5 to 9, from evaluation.paper's record.

The comparison with the paper's CoT uses the summed absolute joint powers (section 3.3.2's
text, DESIGN.md: the stricter reading, the project's CoT); |q_dot^T tau| (eqs. 15 and 24 as
printed) is shown in its own row beside it. A cell reads "ours (paper)"; with two seeds,
"mean ± half the spread (paper)" and the seeds' values in the JSON; a column that was not
run reads "n/a" with its reason under the table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from multigait_control.evaluation.courses import COURSES
from multigait_msgs_py.gait_table import FSM_TABLE

#: Table 6 of the paper: column key -> row -> value.
TABLE6_COLUMNS = ("walk_0.8", "walk_1.6", "trot_1.2", "trot_2.4", "gallop_2.0", "gallop_3.2", "fsm", "selector")
TABLE6_LABELS = ("Walk 0.8 Hz", "Walk 1.6 Hz", "Trot 1.2 Hz", "Trot 2.4 Hz", "Gallop 2.0 Hz", "Gallop 3.2 Hz",
                 "FSM", "Ours (selector)")
_P6 = {
    "rmse_L": (0.1034, 0.0920, 0.0954, 0.0982, 0.0966, 0.0941, 0.1125, 0.0929),
    "rmse_M": (0.3768, 0.1430, 0.1365, 0.0860, 0.0621, 0.0625, 0.0827, 0.0620),
    "rmse_H": (0.8916, 0.4997, 0.3042, 0.0880, 0.0760, 0.0500, 0.0650, 0.0522),
    "cot_avg": (0.7241, 0.4733, 0.6886, 0.6041, 0.5675, 0.4514, 0.4531, 0.4306),
    "tsr_fractal": (0.90, 0.95, 1.00, 1.00, 0.80, 0.85, 1.00, 1.00),
    "tsr_slope": (0.85, 0.85, 1.00, 1.00, 0.65, 0.70, 1.00, 1.00),
    "tsr_discrete": (0.80, 0.95, 1.00, 0.95, 0.70, 0.60, 0.75, 1.00),
    "tsr_gaps": (0.80, 0.80, 0.90, 1.00, 0.80, 0.80, 1.00, 0.95),
    "tsr_projectile": (0.95, 1.00, 1.00, 1.00, 1.00, 1.00, 1.00, 1.00),
}
TABLE6_PAPER = {c: {row: v[i] for row, v in _P6.items()} for i, c in enumerate(TABLE6_COLUMNS)}
ROWS = (("rmse_L", "RMSE(Δv_L) m/s"), ("rmse_M", "RMSE(Δv_M) m/s"), ("rmse_H", "RMSE(Δv_H) m/s"),
        ("cot_avg", "CoT_avg, Σ\\|q̇τ\\| (text; compared)"), ("cot_net_avg", "CoT_avg, \\|q̇ᵀτ\\| (eqs. 15/24)"),
        ("tsr_fractal", "TSR fractal"), ("tsr_slope", "TSR slope"), ("tsr_discrete", "TSR discrete"),
        ("tsr_gaps", "TSR gaps"), ("tsr_projectile", "TSR projectile"))
PAPER_ROW = {"cot_net_avg": "cot_avg"}
#: Table 7 of the paper: speed (m/s) -> (ours, EG, convex MPC).
TABLE7_PAPER = {0.375: (0.3551, 0.8059, 2.2390), 0.9: (0.3803, 0.3936, 0.7506), 1.5: (0.3937, 0.5841, 0.5871)}


def cells(column_runs: list[dict]) -> dict:
    """Table 6's cells of one column from its seeds' runs: {row: [value per seed]}."""
    out: dict[str, list] = {}
    for run in column_runs:
        flat, tsr = run.get("flat") or {}, run.get("tsr") or {}
        rm = flat.get("rmse", {})
        for row, speed in (("rmse_L", "0.375"), ("rmse_M", "0.9"), ("rmse_H", "1.5")):
            out.setdefault(row, []).append(rm.get(speed, {}).get("tracking_rmse"))
        out.setdefault("cot_avg", []).append(flat.get("cot_avg"))
        out.setdefault("cot_net_avg", []).append(flat.get("cot_net_avg"))
        for course in COURSES:
            out.setdefault(f"tsr_{course}", []).append(tsr.get(course, {}).get("tsr"))
        for speed in ("0.375", "0.9", "1.5"):
            out.setdefault(f"cot_at_{speed}", []).append(rm.get(speed, {}).get("cot"))
            out.setdefault(f"cot_net_at_{speed}", []).append(rm.get(speed, {}).get("cot_net"))
    return out


def fmt(values: list, digits: int = 4) -> str:
    """One seed: the value; several: mean ± half their spread (max - min); none: n/a."""
    x = [v for v in values if v is not None]
    if not x:
        return "n/a"
    if len(x) == 1:
        return f"{x[0]:.{digits}f}"
    return f"{np.mean(x):.{digits}f} ± {(max(x) - min(x)) / 2:.{digits}f}"


def table6(record: dict) -> str:
    cols = record["columns"]
    head = "| | " + " | ".join(TABLE6_LABELS) + " |\n|---|" + "---|" * len(TABLE6_LABELS) + "\n"
    lines, notes = [], []
    for row, label in ROWS:
        out = []
        for key in TABLE6_COLUMNS:
            c = cols.get(key, {})
            ours = fmt(cells(c.get("runs", [])).get(row, []), 2 if row.startswith("tsr") else 4)
            paper = TABLE6_PAPER[key][PAPER_ROW.get(row, row)]
            out.append(f"{ours} ({paper:.{2 if row.startswith('tsr') else 4}f})")
        lines.append(f"| {label} | " + " | ".join(out) + " |")
    for key, label in zip(TABLE6_COLUMNS, TABLE6_LABELS, strict=True):
        c = cols.get(key, {})
        if not c.get("available", False):
            notes.append(f"- {label}: not available: {c.get('reason', 'not run')}")
        elif c.get("note"):
            notes.append(f"- {label}: {c['note']}")
    return ("Table 6, ours (paper). CoT compared with the paper: the summed absolute joint powers (the text's "
            "reading); the |q̇ᵀτ| row (eqs. 15 and 24 as printed) beside it, the paper's figure repeated.\n\n"
            + head + "\n".join(lines) + "\n\n" + _protocol_line(record) + "\n" + "\n".join(notes) + "\n"
            + "".join("\n" + part for part in (union_table(record), tsr_failures(record), safety_summary(record),
                                                boundary_table(record)) if part))


SINGLE_GAIT_COLUMNS = TABLE6_COLUMNS[:6]
MULTIGAIT_COLUMNS = ("fsm", "selector")


def union_cot(record: dict) -> dict:
    """CoT_avg of the multigait columns over one common set of commands: the union of the
    single-gait columns' feasible ranges (issue 26's comparison; each column's own CoT_avg is
    over its own range, which differ). Per column and seed: the mean of both CoT readings over
    its sweep's commands inside the union, how many commands that is, and the share of them
    inside the column's own feasible range. Returns {"ranges": [...], column: [per seed]}."""
    cols = record["columns"]
    ranges = _single_gait_ranges(record)
    out: dict = {"ranges": ranges}
    if not ranges:
        return out
    for key in MULTIGAIT_COLUMNS:
        for run in cols.get(key, {}).get("runs", []):
            sw, own = run["flat"]["sweep"], run["flat"].get("feasible_range")
            c = np.asarray(sw["command"])
            inside = np.any([_within(c, r) for r in ranges], axis=0)
            if not inside.any():
                continue
            mine = _within(c, own) if own else np.zeros(len(c), bool)
            out.setdefault(key, []).append({
                "cot": float(np.mean(np.asarray(sw["cot"])[inside])),
                "cot_net": float(np.mean(np.asarray(sw["cot_net"])[inside])),
                "commands": int(inside.sum()), "feasible_share": float(np.mean(mine[inside]))})
    return out


def _single_gait_ranges(record: dict) -> list:
    """The feasible ranges (m/s) of every single-gait column and seed that has one."""
    cols = record["columns"]
    return [r["flat"]["feasible_range"] for k in SINGLE_GAIT_COLUMNS for r in cols.get(k, {}).get("runs", [])
            if r.get("flat", {}).get("feasible_range")]


def union_span(record: dict) -> tuple[float, float] | None:
    """(lowest, highest) command (m/s) of the union of the single-gait columns' feasible ranges,
    None before any has one: the switching-safety batch's common command range."""
    ranges = _single_gait_ranges(record)
    return (min(r[0] for r in ranges), max(r[1] for r in ranges)) if ranges else None


def _within(command: np.ndarray, rng) -> np.ndarray:
    """Which commands (m/s) lie in the (low, high) range, ends included (the sweep's grid floats)."""
    return (command >= rng[0] - 1e-9) & (command <= rng[1] + 1e-9)


def union_table(record: dict) -> str:
    """The multigait columns' CoT over the union of the single gaits' feasible ranges, Markdown."""
    u = union_cot(record)
    if not any(k in u for k in MULTIGAIT_COLUMNS):
        return ""
    lo, hi = min(r[0] for r in u["ranges"]), max(r[1] for r in u["ranges"])
    lines = [f"Over one set of commands, the union of the single-gait columns' feasible ranges ({lo:.2f} to "
             f"{hi:.2f} m/s, every sweep command inside any of them), CoT Σ\\|q̇τ\\| / \\|q̇ᵀτ\\|:", "",
             "| column | CoT_avg | commands | inside its own feasible range |", "|---|---|---|---|"]
    for key in MULTIGAIT_COLUMNS:
        for i, r in enumerate(u.get(key, [])):
            label = _seed_label(record, key, i)
            lines.append(f"| {label} | {r['cot']:.4f} / {r['cot_net']:.4f} | {r['commands']} | "
                         f"{100 * r['feasible_share']:.0f} % |")
    if len(u.get("fsm", [])) and len(u.get("selector", [])):
        ratios = [r["cot"] / u["fsm"][0]["cot"] for r in u["selector"]]
        each = (f"{ratios[0]:.3f}" if len(ratios) == 1 else
                ", ".join(f"{x:.3f} (seed {i + 1})" for i, x in enumerate(ratios)) + f"; mean {np.mean(ratios):.3f}")
        lines += ["", f"Selector / FSM: {each} (the paper: 0.4306 / 0.4531 = 0.950)."]
    return "\n".join(lines) + "\n"


def _seed_label(record: dict, key: str, i: int) -> str:
    """A multigait column's label, naming the seed when the column has several runs."""
    c = record["columns"].get(key, {})
    return c.get("label", key) + (f" seed {i + 1}" if len(c.get("runs", [])) > 1 else "")


#: Table 5's switching speeds (m/s): the tops of its bands but the last.
FSM_BOUNDARIES = tuple(b.high for b in FSM_TABLE[:-1])
BOUNDARY_HALF_WIDTH = 0.1  # m/s either side of a boundary


def boundary_switches(record: dict) -> dict:
    """Gait switches near Table 5's switching speeds under the sweep's command noise (issue 26):
    per multigait column and boundary, the mean count of gait switches per flat trial over the
    sweep commands within BOUNDARY_HALF_WIDTH of it. {column: [{boundary: mean} per seed]}."""
    out: dict = {}
    for key in MULTIGAIT_COLUMNS:
        for run in record["columns"].get(key, {}).get("runs", []):
            sw = run.get("flat", {}).get("sweep", {})
            if not sw.get("gait_switches") or sw["gait_switches"][0] is None:
                continue
            c, n = np.asarray(sw["command"]), np.asarray(sw["gait_switches"], float)
            w = BOUNDARY_HALF_WIDTH
            out.setdefault(key, []).append({b: float(np.mean(n[_within(c, (b - w, b + w))])) for b in FSM_BOUNDARIES})
    return out


def boundary_table(record: dict) -> str:
    """boundary_switches as Markdown."""
    b = boundary_switches(record)
    if not b:
        return ""
    p = record["protocol"]
    lines = [f"Gait switches per {p['duration']} s flat trial under the {p['command_noise']} m/s command noise, "
             f"mean over the sweep's commands within {BOUNDARY_HALF_WIDTH} m/s of Table 5's switching speeds "
             f"(at {FSM_BOUNDARIES[-1]} m/s the FSM changes only the gallop's frequency, no gait):", "",
             "| column | " + " | ".join(f"{x} m/s" for x in FSM_BOUNDARIES) + " |",
             "|---|" + "---|" * len(FSM_BOUNDARIES)]
    for key, rows in b.items():
        for i, row in enumerate(rows):
            lines.append(f"| {_seed_label(record, key, i)} | " + " | ".join(f"{row[x]:.1f}" for x in FSM_BOUNDARIES)
                         + " |")
    return "\n".join(lines) + "\n"


def safety_summary(record: dict) -> str:
    """Fig. 9's switching ratio (max |q̇| in the second after a switch over the second after
    that) of the multigait columns, each seed: median and 90th percentile, Markdown."""
    lines = []
    for key in MULTIGAIT_COLUMNS:
        for i, run in enumerate(record["columns"].get(key, {}).get("runs", [])):
            s = run.get("safety")
            if not s or not s.get("ratio"):
                continue
            r = np.asarray(s["ratio"], float)
            label, falls = _seed_label(record, key, i), s.get("falls_in_window", "n/a")
            lo, hi = s.get("command_range") or (float("nan"), float("nan"))
            lines.append(f"| {label} | {lo:.2f}-{hi:.2f} | {len(r)} | {np.median(r):.3f} | "
                         f"{np.percentile(r, 90):.3f} | {100 * np.mean(r > 1.0):.0f} % | {falls} |")
    if not lines:
        return ""
    return ("Switching safety (Fig. 9): max |q̇| over the second after a gait switch / over the second after "
            "that (lower: a gentler switch); commands jump between Table 5's rows within the range, which "
            "is the union of the single gaits' feasible ranges for every column:\n\n| column | commands (m/s) | "
            "switches | median | 90th percentile | above 1 | falls in the window |\n|---|---|---|---|---|---|---|\n"
            + "\n".join(lines) + "\n")


def tsr_failures(record: dict) -> str:
    """How the TSR trials that failed ended, per column, seed and course, Markdown: "fell /
    timed out" (a trial neither across the line nor fallen when the time limit came)."""
    lines = []
    for key, label in zip(TABLE6_COLUMNS, TABLE6_LABELS, strict=True):
        runs = record["columns"].get(key, {}).get("runs", [])
        for i, run in enumerate(runs):
            tsr = run.get("tsr")
            if tsr:
                lines.append(_tsr_failure_row(label + (f" seed {i + 1}" if len(runs) > 1 else ""), tsr))
    if not lines:
        return ""
    return ("Failed TSR trials by how they ended, fell / timed out (neither across the line nor fallen "
            "within the limit):\n\n| column | " + " | ".join(COURSES) + " |\n|---|" + "---|" * len(COURSES) + "\n"
            + "\n".join(lines) + "\n")


def _tsr_failure_row(label: str, tsr: dict) -> str:
    """One run's "fell / timed out" per course, a Markdown row."""
    cells = []
    for course in COURSES:
        c = tsr.get(course)
        if not isinstance(c, dict) or "fell_at_s" not in c:
            cells.append("n/a")
            continue
        failed = [f is not None or x is None for f, x in zip(c["fell_at_s"], c["crossed_at_s"], strict=True)]
        fell = sum(f is not None for f in c["fell_at_s"])
        cells.append(f"{fell} / {sum(failed) - fell}")
    return f"| {label} | " + " | ".join(cells) + " |"


def table7(record: dict) -> str:
    cols = record["columns"]
    ours_key = record.get("table7_ours", "selector")
    ours_label = cols.get(ours_key, {}).get("label", ours_key)
    labels = {"ours": ours_label if ours_label.startswith("Ours") else f"Ours ({ours_label})", "eg": "EG",
              "mpc": "Convex MPC"}
    keys = {"ours": ours_key, "eg": "eg", "mpc": "mpc"}
    lines, notes = [], []
    for speed in ("0.375", "0.9", "1.5"):
        row = []
        for j, name in enumerate(("ours", "eg", "mpc")):
            c = cells(cols.get(keys[name], {}).get("runs", []))
            paper = TABLE7_PAPER[float(speed)][j]
            row.append(f"{fmt(c.get(f'cot_at_{speed}', []))} / {fmt(c.get(f'cot_net_at_{speed}', []))} ({paper:.4f})")
        lines.append(f"| {speed} | " + " | ".join(row) + " |")
    for name in ("ours", "eg", "mpc"):
        c = cols.get(keys[name], {})
        if not c.get("available", False):
            notes.append(f"- {labels[name]}: not available: {c.get('reason', 'not run')}")
    return ("Table 7, CoT at three commands (flat, 40 s, no command noise): Σ|q̇τ| / |q̇ᵀτ| (paper). The paper's "
            "figure is compared with the first, the summed absolute joint powers.\n\n"
            "| v* (m/s) | " + " | ".join(labels.values()) + " |\n|---|---|---|---|\n" + "\n".join(lines) + "\n\n"
            + _protocol_line(record) + "\n" + "\n".join(notes) + "\n")


def _protocol_line(record: dict) -> str:
    p = record["protocol"]
    return (f"Protocol: {p['duration']} s per flat trial, sweep every {p['step']} m/s with {p['command_noise']} m/s "
            f"command noise, {p['tsr_trials']} TSR trials per course within {p['tsr_limit_s']} s, "
            f"{p['safety_switches']} switches; {'QUICK MODE (not the paper protocol); ' if record['quick'] else ''}"
            f"seed {record['seed']}, wall time {record.get('wall_time_s', '?')} s.")


def figures(record: dict, out: Path) -> list[Path]:
    """Fig. 5 (CoT vs command, every column, both readings), Figs. 6-8 (failure rate, tracking
    error, contact error vs command per gait and frequency), Fig. 9 (switching ratios, traces)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = {k: c for k, c in record["columns"].items() if c.get("available") and c.get("runs")}
    written = []
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.5))
    for c in cols.values():
        s = (c["runs"][0].get("flat") or {}).get("sweep")
        if s and s["command"]:
            for a, k in zip(ax, ("cot", "cot_net"), strict=True):
                a.plot(s["command"], s[k], marker=".", label=c["label"])
    for a, t in zip(ax, ("Σ|q̇τ| / (m g v) (text)", "|q̇ᵀτ| / (m g v) (eqs. 15/24)"), strict=True):
        a.set(title=f"Fig. 5: CoT, {t}", xlabel="forward command (m/s)", ylabel="CoT", ylim=(0, 3))
        _legend(a, 7)
    written.append(_save(fig, out / "fig5_cot.png", plt))
    for num, key, title, limit in ((6, "failure_rate", "failure rate (1/s)", 0.05),
                                   (7, "tracking_rmse", "tracking RMSE (m/s)", 0.3),
                                   (8, "contact_error", "contact-state error", 0.3)):
        fig, ax = plt.subplots(1, 3, figsize=(14, 4))
        for a, gait in zip(ax, ("walk", "trot", "gallop"), strict=True):
            for ck, c in cols.items():
                s = (c["runs"][0].get("flat") or {}).get("sweep")
                if ck.startswith(gait + "_") and s and s["command"] and s[key][0] is not None:
                    a.plot(s["command"], s[key], marker=".", label=c["label"])
            a.axhline(limit, color="k", ls="--", lw=0.8)
            a.set(title=f"Fig. {num}: {gait}, {title}", xlabel="forward command (m/s)")
            _legend(a, 8)
        written.append(_save(fig, out / f"fig{num}_{key}.png", plt))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    for key, c in cols.items():
        s = c["runs"][0].get("safety")
        if not s or not s["ratio"]:
            continue
        ax[0].hist(s["ratio"], bins=40, alpha=0.5, label=f"{c['label']} all joints")
        ax[0].hist(s["ratio_hip"], bins=40, alpha=0.4, histtype="step", label=f"{c['label']} hips")
        panel = ax[1] if key == "selector" else ax[2]
        if s["typical"]:
            panel.plot(s["typical"]["t_s"], s["typical"]["all_abs_qd"], label="max |q̇|, all joints")
            panel.plot(s["typical"]["t_s"], s["typical"]["hip_abs_qd"], label="max |q̇|, hips")
            panel.axvline(0.0, color="k", lw=0.8)
            panel.set(title=f"Fig. 9{'b' if key == 'selector' else 'c'}: {c['label']}, a typical switch",
                      xlabel="time from the switch (s)", ylabel="rad/s")
            panel.legend(fontsize=8)
    for panel, name in ((ax[1], "Fig. 9b: the selector"), (ax[2], "Fig. 9c: the FSM")):
        if not panel.lines:
            panel.set(title=name)
            panel.text(0.5, 0.5, "not available", ha="center", va="center", transform=panel.transAxes)
    ax[0].set(title="Fig. 9a: joint-velocity ratio at a switch", xlabel="max |q̇| first s / next s")
    _legend(ax[0], 7)
    written.append(_save(fig, out / "fig9_safety.png", plt))
    return written


def _legend(ax, size: int) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=size)


def _save(fig, path: Path, plt) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
