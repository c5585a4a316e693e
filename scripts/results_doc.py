"""Write docs/RESULTS.md and the README's results block from the committed results/ (JSON, results/eval tables).

    python scripts/results_doc.py            # rewrite both
    python scripts/results_doc.py --check    # exit 1 if either differs from what results/ gives

Standalone on purpose (standard library only, no project import): the figures come from the files
the evaluations wrote, so the documents cannot drift from them (test/test_docs.py runs --check).
The paper's figures (Table 6, Table 7) are the specification, not results, and live here as
constants.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "results"
DOC = REPO / "docs" / "RESULTS.md"
README = REPO / "README.md"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"

GAITS = ("walk", "trot", "gallop")
# Table 6 of the paper: RMSE of the velocity tracking at 0.375 / 0.9 / 1.5 m/s, and CoT_avg.
PAPER = {
    ("walk", "0.8"): ((0.1034, 0.3768, 0.8916), 0.7241),
    ("walk", "1.6"): ((0.0920, 0.1430, 0.4997), 0.4733),
    ("trot", "1.2"): ((0.0954, 0.1365, 0.3042), 0.6886),
    ("trot", "2.4"): ((0.0982, 0.0860, 0.0880), 0.6041),
    ("gallop", "2.0"): ((0.0966, 0.0621, 0.0760), 0.5675),
    ("gallop", "3.2"): ((0.0941, 0.0625, 0.0500), 0.4514),
}
# The range targets of issue 8 (at least these, at both frequencies), in m/s.
TARGET_RANGE = {"walk": (0.1, 0.4), "trot": (0.3, 1.3), "gallop": (0.9, 2.5)}
SPEEDS = ("0.375", "0.9", "1.5")
# Table 7 of the paper: CoT of the proposed selector at 0.375 / 0.9 / 1.5 m/s.
PAPER_TABLE7_OURS = (0.3551, 0.3803, 0.3937)


def _load(path: Path):
    return json.loads(path.read_text())


def _rng(r) -> str:
    if r == "absent":
        return "not swept"
    if not r:
        return "none"
    lo, hi = r
    return f"{lo:.1f}-{hi:.1f}"


def _f(x, nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{nd}f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def feasibility(sub: str = "") -> dict[str, dict]:
    """gait -> the feasibility JSON (results/feasibility_<gait>.json, or under results/<sub>/)."""
    base = RESULTS / sub if sub else RESULTS
    return {g: _load(base / f"feasibility_{g}.json") for g in GAITS if (base / f"feasibility_{g}.json").exists()}


def _sweep_note(feas: dict[str, dict]) -> str:
    d = next(iter(feas.values()))
    iters = ", ".join(f"{g} {f['training'].get('iterations', '?'):,}" for g, f in feas.items())
    noise = "with the training's observation noise" if d["obs_noise"] else "exact observations"
    return (f"{d['duration_s']:.0f} s per command, command noise {d['command_noise']} m/s, {noise}, "
            f"physics step {d['physics_dt'] * 1000:.0f} ms; "
            f"thresholds: failure rate {d['thresholds']['failure_rate']}, "
            f"RMSE {d['thresholds']['tracking_rmse']} m/s, contact error {d['thresholds']['contact_error']}; "
            f"speed criterion: at least {d['speed_criterion']['ratio']:.0%} of commands from "
            f"{d['speed_criterion']['min_command']} m/s; body-contact criterion: a thigh, a calf or the trunk on the "
            f"ground at most {d['body_contact_criterion']:.0%} of control steps. Policies at iteration: {iters}.")


def feasibility_rows(feas: dict[str, dict]) -> list[list[str]]:
    rows = []
    for g, d in feas.items():
        for hz, s in d["summary"].items():
            rows.append([
                f"{g} {hz} Hz", _rng(s["feasible_range"]), _rng(s.get("feasible_range_speed_ratio", "absent")),
                _rng(s.get("feasible_range_body_contact", "absent")), _rng(s.get("feasible_range_all", "absent")),
                " / ".join(_f(s[f"rmse_at_{v}"]) for v in SPEEDS),
                " / ".join(_f(s[f"cot_at_{v}"], 2) for v in SPEEDS),
                _f(s["cot_avg"], 2), _f(s.get("cot_net_avg"), 2),
            ])
    return rows


FEAS_HEADER = ["policy", "range, paper's 3 criteria", "+ speed", "+ body contact", "all", "RMSE at 0.375 / 0.9 / 1.5",
               "CoT at 0.375 / 0.9 / 1.5", "CoT_avg (sum abs)", "CoT_avg (eq. 24 as printed)"]


def range_avg(result: dict, key: str, rng) -> float | None:
    """Mean of ``result[key]`` over the commands inside ``rng`` (low, high) m/s; None without one."""
    if not rng or rng == "absent":
        return None
    vals = [x for x, c in zip(result[key], result["command"]) if rng[0] - 1e-9 <= c <= rng[1] + 1e-9]
    return sum(vals) / len(vals) if vals else None


#: Paragraphs of table6.md / table7.md that the README's block leaves to docs/RESULTS.md.
README_SKIPS = ("Failed TSR trials",)


def eval_tables(skip: tuple[str, ...] = ()) -> list[str] | None:
    """Tables 6 and 7 as evaluation.paper wrote them (results/eval/table6.md, table7.md: their
    tables, the union-range comparison and the notes), or None before a full run is committed.
    ``skip``: paragraphs starting so are left out, with the table that follows one."""
    t6, t7 = RESULTS / "eval" / "table6.md", RESULTS / "eval" / "table7.md"
    if not (t6.exists() and t7.exists()) or "QUICK MODE" in t6.read_text():
        return None
    out = ["Section 4.2's evaluation, `python -m multigait_control.evaluation.paper` "
           "([results/eval/](results/eval/README.md)):", ""]
    for path in (t6, t7):
        paras, drop = [], False
        for para in path.read_text().strip("\n").split("\n\n"):
            if drop and para.startswith("|"):
                drop = False
                continue
            drop = para.startswith(skip) if skip else False
            if not drop:
                paras.append(para)
            drop = drop and para.rstrip().endswith(":")
        out += ["\n\n".join(paras), ""]
    return "\n".join(out[:-1]).split("\n")


def readme_block() -> list[str]:
    """The README's tables against the paper: Tables 6 and 7 of results/eval/ once committed
    (eval_tables), else Table 6's single-gait rows from results/feasibility_*.json: each range and
    CoT_avg over the commands that pass every criterion (the paper's three, speed and body contact)."""
    tables = eval_tables(README_SKIPS)
    if tables is not None:
        return tables + ["", "How the failed TSR trials ended, the single-gait feasibility sweeps (ranges under each "
                         "criterion, power, sim-to-sim, step responses) and the demo: "
                         "[docs/RESULTS.md](docs/RESULTS.md)."]
    return feasibility_block()


def feasibility_block() -> list[str]:
    """Table 6's single-gait rows from results/feasibility_*.json (readme_block's fallback)."""
    feas = feasibility()
    rows = []
    for g, d in feas.items():
        for hz, s in d["summary"].items():
            (p_rmse, p_cot) = PAPER[(g, hz)]
            lo, hi = TARGET_RANGE[g]
            rng = s.get("feasible_range_all", "absent")
            r = d["results"][hz]
            rows.append([
                f"{g} {hz} Hz", f"{_rng(rng)} ({_rng(s['feasible_range'])})", f"{lo:.1f}-{hi:.1f}",
                " / ".join(_f(s[f"rmse_at_{v}"], 2) for v in SPEEDS), " / ".join(f"{x:.2f}" for x in p_rmse),
                f"{_f(range_avg(r, 'cot', rng), 2)} ({_f(range_avg(r, 'cot_net', rng), 2)})", f"{p_cot:.2f}",
            ])
    out = ["Single-gait policies in `policies/`, swept by `evaluation.feasibility` (flat ground, 0.1 m/s command "
           "noise, `results/feasibility_<gait>.json`), against the paper's Table 6 (one seed here, 20 there):", ""]
    out += _table(["policy", "feasible range, all criteria (paper's 3)", "target (issue 8)",
                   "RMSE at 0.375 / 0.9 / 1.5 m/s", "paper", "CoT_avg sum abs (eq. 24 as printed)", "paper"], rows)
    out += ["", "Range: the paper's three criteria, at least 80 % of the command, and no thigh, calf or trunk on "
            "the ground (in brackets: the paper's three alone); CoT_avg over the commands inside it. CoT: summed "
            "absolute joint power over m g v (the targets' reading); in brackets the absolute value of the "
            "summed power, eq. 24 as printed. All figures and the stack checks: [docs/RESULTS.md](docs/RESULTS.md)."]
    return out


def results_doc() -> list[str]:
    out = ["# Results of the committed policies", "",
           "Generated by `python scripts/results_doc.py` from the JSON under `results/` (do not edit by hand; "
           "`test/test_docs.py` fails when this file and `results/` disagree). What writes each file: "
           "[results/README.md](../results/README.md). Each policy is one training seed.", ""]

    feas = feasibility()
    out += ["## Feasible ranges, tracking and CoT (`evaluation.feasibility`)", "", _sweep_note(feas), ""]
    out += _table(FEAS_HEADER, feasibility_rows(feas))
    out += ["", "Ranges in m/s; RMSE in m/s. CoT (sum abs): sum_j |q_dot_j tau_j| / (m g max(|v|, 0.1)), the "
            "reading the targets use; eq. 24 as printed: |sum_j q_dot_j tau_j| / (m g max(|v|, 0.1)).", ""]
    out += ["Against the paper (Table 6) and the range targets:", ""]
    rows = []
    for g, d in feas.items():
        for hz, s in d["summary"].items():
            p_rmse, p_cot = PAPER[(g, hz)]
            lo, hi = TARGET_RANGE[g]
            rows.append([f"{g} {hz} Hz", f"{lo:.1f}-{hi:.1f}", " / ".join(f"{x:.3f}" for x in p_rmse), f"{p_cot:.3f}",
                         "-" if s["cot_avg"] is None else f"{s['cot_avg'] / p_cot:.2f}x"])
    out += _table(["policy", "range target (issue 8)", "paper RMSE at 0.375 / 0.9 / 1.5", "paper CoT_avg",
                   "ours (sum abs) / paper"], rows)

    quiet = feasibility("noiseless")
    if quiet:
        out += ["", "## The same sweep without the command noise "
                "(`--command-noise 0`, results/noiseless/: issue 29's targets)", "", _sweep_note(quiet), ""]
        out += _table(FEAS_HEADER, feasibility_rows(quiet))

    noisy = feasibility("obs_noise")
    if noisy:
        out += ["", "## The same sweep with the training's observation noise (`--obs-noise`, results/obs_noise/)", "",
                _sweep_note(noisy), ""]
        out += _table(FEAS_HEADER, feasibility_rows(noisy))

    power = sorted(RESULTS.glob("power_*.json"))
    if power:
        out += ["", "## Power at one command on the 1 kHz core (`evaluation.power`)", ""]
        rows = []
        for p in power:
            d = _load(p)
            rows.append([f"{d['gait']} {d['frequency']} Hz", f"{d['speed']}", _f(d["mean_speed"]),
                         _f(d["tracking_rmse"]),
                         f"{d['abs_w']:.1f}", f"{d['positive_w']:.1f}", f"{d['negative_w']:.1f}", _f(d["cot"], 2),
                         _f(d["cot_net"], 2), _f(d["cot_positive"], 2), "yes" if d["fell"] else "no"])
        out += _table(["policy", "command (m/s)", "mean speed", "RMSE", "sum abs power (W)", "positive (W)",
                       "negative (W)", "CoT (sum abs)", "CoT (eq. 24)", "CoT (positive work)", "fell"], rows)

    out += ["", "## Stack against the batched evaluation (`evaluation.sim2sim`)", ""]
    rows = []
    for g in GAITS:
        p = RESULTS / f"sim2sim_{g}.json"
        if p.exists():
            for r in _load(p):
                rows.append([f"{g} {r['frequency']} Hz", f"{r['speed']}", _f(r["stack_rmse"]), _f(r["batched_rmse"]),
                             _f(r["difference"]), f"{r['tolerance']}", "pass" if r["pass"] else "FAIL",
                             "yes" if r["fell"] else "no"])
    out += _table(["policy", "command (m/s)", "stack RMSE", "batched RMSE", "difference", "tolerance", "", "fell"],
                  rows)

    out += ["", "## Step responses from standstill (`evaluation.step_response`)", ""]
    rows = []
    for g in GAITS:
        p = RESULTS / "step_response" / f"{g}.json"
        if p.exists():
            d = _load(p)
            for hz, f in d["frequencies"].items():
                rs = f["responses"]
                t90 = [r["t90_s"] for r in rs if r["t90_s"] is not None]
                rows.append([f"{g} {hz} Hz", _rng(f["feasible_range"]), str(len(rs)),
                             f"{min(t90):.2f}-{max(t90):.2f}" if t90 else "-",
                             str(sum(r["fell"] for r in rs)), str(len(f["missed"]))])
    out += _table(["policy", "feasible range (m/s)", "commands", "t90 (s)", "falls", "missed (t90 over 3 s or a fall)"],
                  rows)

    hand = [p for p in (RESULTS / "handoff_trot_walk.json", RESULTS / "handoff_trot_walk_blend0.json") if p.exists()]
    if hand:
        out += ["", "## Trot-to-walk handoffs over a trot stride (`evaluation.handoff`)", ""]
        rows = []
        for p in hand:
            d = _load(p)
            for v, s in d["speeds"].items():
                rows.append([f"{d['from']} -> {d['to']}", f"{d['blend_s']}", v, f"{s['falls']} of {s['handoffs']}"])
        out += _table(["switch", "cross-fade (s)", "speed (m/s)", "falls"], rows)

    steps = sorted((RESULTS / "command_steps").glob("*.json"))
    if steps:
        out += ["", "## Random command steps through the FSM (`evaluation.command_steps`, 1 kHz core)", ""]
        rows = []
        for p in steps:
            d = _load(p)
            kind = "step-ups" if p.name.startswith("step_ups") else "random steps"
            rows.append([p.name, kind, f"{d['minutes']:g}", str(d["seed"]), f"{d['accel']:g}",
                         "on" if d["speed_guard"] else "off", f"{d.get('blend_s', 0.0):g}",
                         f"{d['falls']} in {d['commands']}"])
        out += _table(["file", "schedule", "min", "seed", "slew (m/s^2, 0 raw)", "speed guard", "cross-fade (s)",
                       "falls in commands"], rows)

    demo = RESULTS / "demo" / "summary.json"
    if demo.exists():
        d = _load(demo)
        who = {"learned": "the learned selector", "fsm": "the FSM"}.get(d.get("selector"), d.get("selector"))
        out += ["", f"## The demo (`bash scripts/demo.sh`: {who} over the ramp profile, lock-step)", ""]
        rows = [[g, f"{s['share']:.2f}", _f(s["mean_command"], 2), _f(s["mean_speed"], 2), _f(s["tracking_rmse"]),
                 _f(s["cot"], 2), _f(s["power"]["cot_net"], 2)] for g, s in d["gaits"].items()]
        o = d["overall"]
        rows.append(["overall", "1.00", "", "", _f(o["tracking_rmse"]), _f(o["cot"], 2), ""])
        out += _table(["gait", "share of time", "mean command (m/s)", "mean speed (m/s)", "RMSE (m/s)",
                       "CoT (sum abs)", "CoT (eq. 24)"], rows)
        gait = [s for s in d["switches"] if s["from"][0] != s["to"][0]]
        within = [abs(s["to"][1] - s["from"][1]) for s in d["switches"] if s["from"][0] == s["to"][0]]
        sw = ", ".join(f"{s['t']:.1f} s {s['from'][0]} {s['from'][1]} -> {s['to'][0]} {s['to'][1]}" for s in gait)
        freq = (f"; and {len(within)} frequency changes within a gait (mean {sum(within) / len(within):.3f} Hz)"
                if within else "")
        out += ["", f"{d['duration_s']:.1f} s of sim time, real-time factor {d['real_time_factor']:.2f}; "
                f"gait switches: {sw}{freq}."]

    tables = eval_tables()
    if tables is not None:
        return out + ["", "## Tables 6 and 7 (`evaluation.paper`)", "", *tables]
    out += ["", "## Not measured yet", "",
            "The paper's multigait evaluation (Table 6's FSM and learned-selector columns, the terrain success "
            "rates, Table 7 against EG and convex MPC, Figs. 5 and 9) is in progress (issues 26 and 27); "
            "for reference, Table 7 gives the learned selector's CoT as "
            f"{' / '.join(f'{x:.3f}' for x in PAPER_TABLE7_OURS)} "
            "at 0.375 / 0.9 / 1.5 m/s."]
    return out


def render_readme(text: str) -> str:
    block = "\n".join([BEGIN, *readme_block(), END])
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        raise SystemExit(f"README.md has no {BEGIN} ... {END} block")
    return pattern.sub(lambda _: block, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing; exit 1 on a difference")
    a = ap.parse_args(argv)
    doc = "\n".join(results_doc()) + "\n"
    readme = render_readme(README.read_text())
    if a.check:
        stale = [str(p.relative_to(REPO)) for p, new in ((DOC, doc), (README, readme))
                 if not p.exists() or p.read_text() != new]
        if stale:
            print("out of date (run python scripts/results_doc.py):", ", ".join(stale), file=sys.stderr)
            return 1
        return 0
    DOC.write_text(doc)
    README.write_text(readme)
    print(f"wrote {DOC.relative_to(REPO)} and the results block of {README.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
