"""Where do the TSR trials fail: stuck, or fallen? Trunk x (m) and height over time, one robot per course.

    python -m experiments.tsr_trace trot_2.4 --speed 0.6 --seconds 30

Runs one column of evaluation.columns on evaluation.courses' five lanes (the TSR protocol's
course, seed 5), one robot per lane at a held forward command, and prints every 5 s each
robot's trunk x (F: it has fallen at least once; the env then respawns it on the start pad) and
trunk height.
"""

from __future__ import annotations

import argparse

import numpy as np

from multigait_control.core.paths import REPO
from multigait_control.evaluation import columns as CL
from multigait_control.evaluation import courses as C
from multigait_control.evaluation import protocol as P
from multigait_control.evaluation.controllers import RunSpec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("column")
    ap.add_argument("--speed", type=float, default=0.6)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=5)
    a = ap.parse_args(argv)
    col = next(c for c in CL.all_columns(REPO / "policies") if c.key == a.column)
    course = C.build_course(P.Protocol().course, a.seed)
    names = list(course.lane_y)
    spawn = np.concatenate([course.spawn(n, np.random.default_rng(0), 1) for n in names])
    cmds = np.full(len(names), a.speed)
    rollout = col.build(RunSpec(cmds, a.seed, a.seconds, terrain=course.terrain, spawn=spawn, nthread=1))
    fell = np.zeros(len(names), bool)
    every = int(round(5.0 / rollout.control_dt))
    for k in range(int(round(a.seconds / rollout.control_dt))):
        ev = rollout.step(cmds)
        fell |= np.asarray(ev["fell"], bool)
        if (k + 1) % every == 0:
            print(f"t = {(k + 1) * rollout.control_dt:4.0f} s  " + "  ".join(
                f"{n} x {x:5.2f}{'F' if f else ' '} z {z:.2f}"
                for n, x, z, f in zip(names, ev["pos"][:, 0], ev["pos"][:, 2], fell, strict=True)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
