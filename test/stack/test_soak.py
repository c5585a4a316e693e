"""The soak command runs the real-time stack for a minute and reports every figure it promises."""

import json
import subprocess
import sys

import pytest

from multigait_control.stack.soak import random_schedule, trained_yaw_range

pytestmark = [pytest.mark.ros]


def test_random_schedule_covers_the_run_within_the_ranges():
    sched = random_schedule(10.0, seed=3, yaw_range=(-0.4, 0.4))
    starts = [s for s, _, _ in sched]
    holds = [b - a for a, b in zip(starts, starts[1:])]
    assert starts[0] == 0.0 and starts[-1] < 600.0 <= starts[-1] + 10.0
    assert all(2.0 <= h <= 10.0 for h in holds)
    assert all(0.0 <= vx <= 2.5 and -0.4 <= wz <= 0.4 for _, vx, wz in sched)
    assert max(vx for _, vx, _ in sched) > 2.0  # the whole speed range is exercised
    assert random_schedule(10.0, seed=3, yaw_range=(-0.4, 0.4)) == sched


def test_trained_yaw_range_is_the_policies_intersection():
    lo, hi = trained_yaw_range("policies")
    assert -0.5 <= lo < 0 < hi <= 0.5


def test_one_minute_soak_reports_rates_memory_recorder_and_real_time(tmp_path):
    out = tmp_path / "soak"
    r = subprocess.run([sys.executable, "-m", "multigait_control.soak", "--minutes", "1", "--out", str(out),
                        "--bag", str(tmp_path / "bag")], capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads((out / "soak.json").read_text())
    print(r.stdout)
    assert 0.95 < res["minutes"] < 1.2
    assert sum(res["nan"].values()) == 0 and res["rejected"] == 0
    assert set(res["rates"]) == {"sim /joint_states", "sim /odom", "policy /joint_command", "selector /gait_command"}
    assert set(res["rss_mb"]) == {"sim", "policy", "selector", "record", "soak"}
    assert all(a > 10 and b > 10 for a, b in res["rss_mb"].values())
    # The stack's own CPU need, per second of sim time, fits the machine with room to spare.
    # Measured on 2-core VMs of CI's kind (CPU s per sim s, sim+policy+selector / all five):
    # 0.80 all five on one VM; 0.89 / 1.47 on another when idle, 0.86 / 1.37 beside one training,
    # 0.81 / 1.26 with both cores busy (fewer idle wake-ups). The recorder and the soak's own watcher
    # are instruments, not the stack: they are bounded with the rest only by the machine itself.
    # Whether it then keeps real time is the machine's doing too: below 0.8 it must have had no CPU
    # left to give.
    cpu, rtf = res["cpu"], res["real_time_factor"]
    assert set(cpu["per_sim_s"]) == {"sim", "policy", "selector", "record", "soak"}, cpu
    per = {n: v for n, v in cpu["per_sim_s"].items() if v is not None}  # a restarted sim has none
    assert "sim" in per or res["sim_restarts"] > 0, cpu
    assert 0 < per.get("sim", 0.1) < 0.5, cpu
    assert sum(v for n, v in per.items() if n in ("sim", "policy", "selector")) < 0.6 * cpu["cores"], cpu
    assert sum(per.values()) < 0.9 * cpu["cores"], cpu
    assert 0.25 < rtf <= 1.02, cpu
    assert rtf > 0.8 or cpu["saturated"], (rtf, cpu)
    # what the run's streams and counts promise, at the sim time it had (nominal 200 and 5 Hz)
    k = min(rtf, 1.0)
    rates = res["rates"]
    assert rates["sim /joint_states"]["median"] > 150 * k and rates["selector /gait_command"]["min"] > 2 * k
    rec = res["recorder"]
    assert rec["joint_states_recorded"] > 8000 * k
    assert rec["joint_states_missing"] <= rec["joint_states_recorded"] // 100
    assert rec["messages"]["/tf"] > 2000 * k and rec["messages"]["/cmd_vel"] > 500
    assert "falls" in r.stdout and "real-time factor" in r.stdout and "CPU s per sim s" in r.stdout
    # the sim's one-second timing reports: 50 control periods each, once the policy has started
    late = res["late_commands"]
    assert 40 * k <= late["seconds"] <= 62 and late["periods"] == pytest.approx(50 * late["seconds"], abs=50)
    assert 0 <= late["periods_missed"] < late["periods"] // 2
    assert all("periods_missed_3s" in f for f in res["fall_log"])
