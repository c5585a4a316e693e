"""Train one gait policy with PPO: ``python -m multigait_control.training.train trot``; or the
learned gait selector over the committed gait policies: ``... train selector``
(training.selector_runner; ``--export`` writes policies/selector.pt); or the emergent-gait
baseline of section 4.1, ``train eg`` (config/train_eg.yaml: no phase input, ``--export``
writes policies/eg.pt).

Resumes from ``<run_dir>/latest.pt`` when it exists (so an interrupted run continues
with the same command), writes TensorBoard logs, a CSV learning curve and a
checkpoint every ``save_interval`` iterations, and exports the TorchScript policy
with its metadata at the end (``--export``).

Overrides: ``--set env.num_envs=128 --set ppo.learning_rate=3e-4``.

Stages: the YAML's ``stages`` list changes settings from a given iteration on, e.g.
``- {from: 850, set: {ppo.entropy_coef: 0.001}}``, so that one command replays the whole
recipe a committed policy was trained with. At a stage boundary the run checkpoints and
continues in the same process under the new config (exactly what a resume would do);
``--set`` overrides win over every stage.
"""

from __future__ import annotations

import argparse
import json
import signal
import time
from pathlib import Path

from multigait_control.core.paths import REPO
from multigait_control.training.config import load_config, next_stage
from multigait_control.training.runner import PPOTrainer
from multigait_msgs_py.gait_table import GAIT_NAMES


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=(*GAIT_NAMES, "selector", "eg"))
    ap.add_argument("--config", help="YAML config (default: config/train_<gait>.yaml)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config entry")
    ap.add_argument("--run-dir", help="checkpoint/log folder (default: runs/<gait>)")
    ap.add_argument("--iterations", type=int, help="train until this many iterations in total")
    ap.add_argument("--max-minutes", type=float, default=None, help="stop (and checkpoint) after this wall time")
    ap.add_argument("--export", action="store_true", help="export policies/<gait>.pt (selector.pt) at the end")
    ap.add_argument("--out", help="with --export, the file to write instead of policies/<gait>.pt")
    ap.add_argument("--torch-threads", type=int, default=None,
                    help="torch threads in every phase (default: runner.collect_threads while collecting, "
                         "runner.update_threads in the PPO update)")
    args = ap.parse_args(argv)

    run_dir = Path(args.run_dir or REPO / "runs" / args.gait)
    run_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    while True:
        done = json.loads((run_dir / "record.json").read_text())["iterations"] if (run_dir / "latest.pt").exists() \
            else 0
        cfg = load_config(args.gait, args.config, args.set, iteration=done)
        if args.iterations:
            cfg["iterations"] = args.iterations
        minutes_left = None if args.max_minutes is None else args.max_minutes - (time.time() - t_start) / 60.0
        if minutes_left is not None and minutes_left <= 0:
            print(f"stopping after {args.max_minutes} min at iteration {done}")
            return 0
        outcome = train_session(args, cfg, run_dir, minutes_left)
        if outcome != "stage":
            return 0


def train_session(args, cfg: dict, run_dir: Path, max_minutes: float | None) -> str:
    """Train from the latest checkpoint under ``cfg`` until the iteration budget, the next
    stage boundary, ``max_minutes`` or a signal; returns "done", "stage" or "stopped"."""
    runner_class = PPOTrainer
    if args.gait == "selector":
        from multigait_control.training.selector_runner import SelectorRunner as runner_class
    runner = runner_class(cfg, run_dir, args.gait,
                    collect_threads=args.torch_threads or cfg["runner"]["collect_threads"],
                    update_threads=args.torch_threads or cfg["runner"]["update_threads"])
    runner.load()
    stage_at = next_stage(runner.stages, runner.record["iterations"])
    end_it = min(cfg["iterations"], stage_at) if stage_at is not None else cfg["iterations"]
    stop_requested: list[int] = []
    # SIGINT/SIGTERM end the run after the current iteration, with a checkpoint, so that a
    # session that ends (or a Ctrl-C) loses nothing and the same command resumes.
    signal.signal(signal.SIGINT, lambda signum, frame: stop_requested.append(signum))
    signal.signal(signal.SIGTERM, lambda signum, frame: stop_requested.append(signum))
    outcome = runner.learn(end_it, max_minutes, stop_requested)
    if outcome == "done" and end_it < cfg["iterations"]:
        print(f"stage boundary at iteration {end_it}: continuing under the next stage's config")
        return "stage"
    if outcome == "done" and args.export:
        print(f"exported {runner.export(Path(args.out) if args.out else REPO / 'policies' / f'{args.gait}.pt')}")
    return outcome


if __name__ == "__main__":
    raise SystemExit(main())
