"""The ``analyze`` executable: gait transitions, joint-velocity ratios, CoT and tracking error from a bag.

    python -m multigait_control.bags.analyze BAG -o out_dir            # out_dir/analysis.json + PNGs
    python -m multigait_control.bags.analyze BAG -o out_dir/run1.json  # that JSON, PNGs beside it

Needs /joint_states, /odom and /gait_command in the bag (/cmd_vel for the tracking error).
Time base: the header stamps of /joint_states and /odom (sim time); /gait_command and
/cmd_vel carry no header and get the sim time in force when they arrived (bag /clock, else
/joint_states stamps; or their own timestamps if recorded with --use-sim-time-stamps).

For each change of the gait command (argmax of the weights changed, or the frequency
changed): the section 4.2.4 ratio (max |q_dot| in the first second after the switch over
the max in the next second) and a Fig. 9b/c-style plot; per segment between changes: CoT
and RMSE of /odom twist.linear.x against /cmd_vel linear.x. See bags.analysis.analyze_run.

Exit status 0; 2 with a one-line message for a bad bag (missing, truncated, corrupt, lacking
the topics, wrong types). Runs without ROS.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from multigait_control.bags.analysis import analyze_run, load_run, write_report
from multigait_control.bags.reader import Bag
from multigait_control.bags.types import BagError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="analyze", description="Analyse gait transitions in a multigait bag.")
    p.add_argument("bag", help="bag directory (or .mcap/.db3 file)")
    p.add_argument("-o", "--output", default="analysis",
                   help="output directory, or a .json path (PNGs go beside it); default ./analysis")
    p.add_argument("--window", type=float, default=1.0, help="ratio window in s (paper: 1)")
    p.add_argument("--max-plots", type=int, default=20, help="at most this many transition plots")
    p.add_argument("--no-plots", action="store_true", help="write the JSON only, no PNG")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = Path(args.output)
    out_dir, json_name = (out.parent, out.name) if out.suffix == ".json" else (out, "analysis.json")
    try:
        if not args.window > 0:
            raise BagError("--window must be > 0")
        with Bag(args.bag) as bag:
            run = load_run(bag)
        report = analyze_run(run, args.window)
        report["bag"] = str(args.bag)
        files = write_report(report, run, out_dir, json_name, args.max_plots, plots=not args.no_plots)
    except BagError as exc:
        print(f"analyze: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"analyze: error: cannot write {out_dir}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    s = report["ratio_summary"]
    ratio = "n/a" if s["mean"] is None else f"{s['mean']:.3f} (n={s['n']})"
    print(f"analyze: {report['gait_changes']} gait and {report['frequency_changes']} frequency changes, "
          f"{len(report['segments'])} segments, mean ratio {ratio}; wrote {files[0]} and {len(files) - 1} plots")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
