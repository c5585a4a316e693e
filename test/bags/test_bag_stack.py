"""The recorder on the real stack (sim in lock-step, policy, selector): every /joint_states is in the bag."""

from __future__ import annotations

import signal

import bag_testutil as bt
import numpy as np
import pytest

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import cdr_stamp_ns
from multigait_msgs_py import topics

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def test_recorder_captures_every_joint_state_of_the_stack(tmp_path):
    from sensor_msgs.msg import JointState

    from multigait_control.testing.untrained import write_policy_dir

    policies = write_policy_dir(tmp_path / "policies")
    ros = bt.RosSide("stack_probe")
    procs = {}
    try:
        probe = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(10000))
        procs["record"] = bt.start(["-m", "multigait_control.bags.record", "-o", str(tmp_path / "bag"), "--topics",
                                    topics.JOINT_STATES, topics.ODOM, topics.GAIT_COMMAND, topics.CLOCK])
        bt.wait_for_line(procs["record"], "recording")
        procs["policy"] = bt.start(["-m", "multigait_control.nodes.policy", "--ros-args", "-p", "use_sim_time:=true",
                                    "-p", f"policy_dir:={policies}",
                                    "-p", "lockstep:=true"])
        procs["selector"] = bt.start(["-m", "multigait_control.nodes.selector", "--ros-args",
                                      "-p", "use_sim_time:=true", "-p", "mode:=fixed",
                                      "-p", "gait:=trot"])
        procs["sim"] = bt.start(["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "joint_state_rate:=500.0"])
        # why: the run lasts about 7 s of wall time, and on a loaded machine the recorder has discovered the
        # sim's publisher seconds after the probe did (CI: an empty bag); count the run from the recorder's match
        # (and the selector's /gait_command, which the analysis below needs)
        matched = [f"{topics.JOINT_STATES}: 1 publisher", f"{topics.GAIT_COMMAND}: 1 publisher"]
        ros.spin_for(120, until=lambda: all(bt.saw_line(procs["record"], m) for m in matched))
        assert all(bt.saw_line(procs["record"], m) for m in matched), f"the recorder did not match {matched} in 120 s"
        # then until the probe has seen 3 s more of sim time (1500 messages at 500 Hz) or 90 s of wall time,
        # with the recorder frozen for 0.5 s of it, as a loaded machine may leave it unscheduled (CI: 11
        # consecutive /joint_states missing, overwritten in the sim's 50-deep writer history before it acked)
        n0 = len(probe)
        ros.spin_for(90, until=lambda: len(probe) >= n0 + 300)
        procs["record"].send_signal(signal.SIGSTOP)
        ros.spin_for(0.5)
        procs["record"].send_signal(signal.SIGCONT)
        ros.spin_for(90, until=lambda: len(probe) >= n0 + 1500)
        for name in ("sim", "policy", "selector"):  # the sim first: nothing is published after this
            code, _, err = bt.stop(procs.pop(name), signal.SIGINT)
        ros.spin_for(1.5)
        said = procs["record"].__dict__.get("seen_lines", [])
        code, _, err = bt.stop(procs.pop("record"), signal.SIGINT)
    finally:
        for p in procs.values():
            p.kill()
            p.communicate()
        ros.close()
    assert code == 0, err
    assert len(probe) >= 500, "the stack did not run"
    with Bag(tmp_path / "bag") as b:
        rec = np.array([cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES])], np.int64)
    seen = np.array([p[0] for p in probe], np.int64)
    assert rec.size, f"no /joint_states in the bag; the recorder said: {''.join(said)[-3000:]}{err[-3000:]}"
    lo, hi = max(seen[0], rec[0]), min(seen[-1], rec[-1])
    assert hi - lo > 0.5e9
    # over the interval both were listening, the bag holds exactly what the probe received (re-sends too);
    # the first stamp is left out: lock-step re-sends of it may reach one before the other has matched
    in_rec = np.sort(rec[(rec > lo) & (rec <= hi)])
    in_probe = np.sort(seen[(seen > lo) & (seen <= hi)])
    assert in_rec.size > 500 and np.array_equal(in_rec, in_probe), _difference(in_rec, in_probe, lo, hi)
    # and no sim step is missing: unique stamps every 2 ms (500 Hz) from the first to the last
    u = np.unique(rec)
    assert np.all(np.diff(u) == 2_000_000), np.flatnonzero(np.diff(u) != 2_000_000)[:10]
    p = bt.run_cli(["-m", "multigait_control.bags.analyze", str(tmp_path / "bag"), "-o", str(tmp_path / "an"),
                    "--no-plots"])
    assert p.returncode == 0, p.stderr


def _run_until_clock(ros, clock, seconds: float, timeout: float = 120.0) -> None:
    ros.spin_for(timeout, until=lambda: clock and max(c[0] for c in clock[-5:]) >= seconds * 1e9)
    assert clock and clock[-1][0] >= seconds * 1e9, "the lock-step stack did not advance"


def test_exact_redrive_reproduces_a_recorded_gait_transition(tmp_path):
    """Record a lock-step run (FSM, a walk -> trot step of /cmd_vel), re-drive it exactly into a
    fresh lock-step stack without a selector: the joint states are equal, sample for sample."""
    from rosgraph_msgs.msg import Clock

    from multigait_control.testing.untrained import write_policy_dir

    policies = write_policy_dir(tmp_path / "policies")
    profile = tmp_path / "step.yaml"
    profile.write_text("rate: 20\nsegments:\n  - hold: {speed: 0.2, duration: 1.0}\n"
                       "  - hold: {speed: 0.7, duration: 10.0}\n")
    # a starting pose drawn from the seed, as the demo's: the re-drive's sim of the same seed starts there too
    sim_args = ["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=lockstep", "-p", "seed:=5",
                "-p", "init_noise:=0.1", "-p", "lockstep_wait_subscribers:=2"]  # the policy node and the recorder
    policy_args = ["-m", "multigait_control.nodes.policy", "--ros-args", "-p", "use_sim_time:=true",
                   "-p", f"policy_dir:={policies}",
                   "-p", "lockstep:=true"]
    # the recorder counts as a listener: the applied commands and gait commands are recorded from t = 0
    recorded_policy_args = [*policy_args, "-p", "stamped_commands:=true", "-p", "lockstep_wait_subscribers:=1"]
    # as `bringup --exact-redrive` starts it: without waiting for the re-driven stream from t = 0, a loaded
    # machine's first ticks ran before /cmd_vel_stamped arrived (CI: 396 states differ from t = 0.025 s)
    redriven_policy_args = [*policy_args, "-p", "stamped_commands:=true"]
    seconds = 2.5
    bags = {}
    for run in ("recorded", "redriven"):
        ros = bt.RosSide(f"clock_{run}")
        clock = ros.probe(topics.CLOCK, Clock, topics.clock_qos())
        procs = {}
        try:
            bags[run] = tmp_path / run
            rec_topics = [] if run == "recorded" else ["--topics", topics.JOINT_STATES, topics.GAIT_COMMAND]
            procs["record"] = bt.start(["-m", "multigait_control.bags.record", "-o", str(bags[run]), *rec_topics])
            bt.wait_for_line(procs["record"], "recording")
            procs["policy"] = bt.start(recorded_policy_args if run == "recorded" else redriven_policy_args)
            if run == "recorded":
                # as bring-up drives a lock-step profile: stamped from t = 0, the policy and the
                # selector waiting for each tick's command
                procs["selector"] = bt.start(["-m", "multigait_control.nodes.selector", "--ros-args",
                                              "-p", "use_sim_time:=true", "-p", "lockstep:=true",
                                              "-p", "stamped_commands:=true", "-p", "mode:=fsm",
                                              "-p", "lockstep_wait_subscribers:=2"])
                procs["profile"] = bt.start(["-m", "multigait_control.nodes.profile", str(profile), "--start", "0",
                                             "--wait-subscribers", "3"])  # policy, selector, recorder
            else:
                procs["replay"] = bt.start(["-m", "multigait_control.bags.replay", str(bags["recorded"]), "--redrive",
                                            "--exact", "--clock-timeout", "60"])
            procs["sim"] = bt.start(sim_args)
            try:
                _run_until_clock(ros, clock, seconds)
            except AssertionError as exc:
                raise AssertionError(f"{run} run: {exc}") from None
            # The command side first: the lock-step sim then holds still with its writer alive,
            # so the recorder gets every state sent (a sim stopped first took the last 0.1 s of
            # states still on their way to a loaded recorder with it: 379 of 401 in one CI run).
            for name in ("policy", "selector", "profile", "replay"):
                if name in procs:
                    code, _, err = bt.stop(procs.pop(name), signal.SIGINT)
                    assert code == 0, (name, err[-2000:])
            ros.spin_for(1.5)
            for name in ("sim", "record"):
                code, _, err = bt.stop(procs.pop(name), signal.SIGINT)
                assert code == 0, (name, err[-2000:])
        finally:
            for p in procs.values():
                p.kill()
                p.communicate()
            ros.close()

    def states(bag_dir):
        with Bag(bag_dir) as b:
            out = {}
            for *_, d in b.messages([topics.JOINT_STATES]):
                out.setdefault(cdr_stamp_ns(d), d)  # lock-step re-sends of a state are identical
            return out

    a, b = states(bags["recorded"]), states(bags["redriven"])
    horizon = int(2.0e9)
    ta = sorted(t for t in a if t <= horizon)
    tb = sorted(t for t in b if t <= horizon)
    assert ta == tb and len(ta) == 401, (len(ta), len(tb))  # 200 Hz over [0, 2] s, from t = 0 in both
    differ = [t for t in ta if a[t] != b[t]]
    assert not differ, f"{len(differ)} joint states differ, first at t={differ[0] / 1e9:.3f} s"
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float32MultiArray

    from multigait_msgs_py.codec import gait_command_from_msg

    with Bag(bags["recorded"]) as rec:
        gaits = [gait_command_from_msg(deserialize_message(d, Float32MultiArray)).active_gait
                 for *_, d in rec.messages([topics.GAIT_COMMAND])]
    assert "walk" in gaits and "trot" in gaits  # the run holds a gait transition
    assert a[ta[-1]] != a[ta[0]]  # and the robot moved


def _difference(rec, seen, lo, hi) -> str:
    """Which stamps (s) the bag and the probe hold a different number of times, for the message."""
    stamps = np.union1d(rec, seen)
    n_rec = np.searchsorted(rec, stamps, "right") - np.searchsorted(rec, stamps, "left")
    n_seen = np.searchsorted(seen, stamps, "right") - np.searchsorted(seen, stamps, "left")
    diff = np.flatnonzero(n_rec != n_seen)
    pairs = [f"{stamps[i] * 1e-9:.3f} s: bag {n_rec[i]}, probe {n_seen[i]}" for i in diff[:12]]
    return (f"window {lo * 1e-9:.3f}-{hi * 1e-9:.3f} s, bag {rec.size}, probe {seen.size}; "
            f"{diff.size} stamps differ: {'; '.join(pairs)}")
