"""Bag core without ROS: writing and reading, splitting, salvage on a full disk, analysis, CLI errors."""

from __future__ import annotations

import json
import threading
import time

import bag_testutil as bt
import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader

from multigait_control.bags.analysis import analyze_run, load_run, velocity_ratio
from multigait_control.bags.player import ExactRedriveSchedule, Player, PlayOptions, RedriveSchedule
from multigait_control.bags.reader import Bag
from multigait_control.bags.types import NS, BagError, cdr_stamp_ns, make_qos
from multigait_control.bags.writer import BagWriter
from multigait_msgs_py import topics


def _js_msgs(n: int, t0_ns: int = bt.WALL0, period_ns: int = 1_000_000):
    z = np.zeros(12)
    return [(t0_ns + k * period_ns, bt.joint_state(k * period_ns, z, z + k, z)) for k in range(n)]


def test_writer_round_trip_split_by_size_and_qos(tmp_path):
    qos = {topics.JOINT_STATES: [make_qos(1, 2, 1, 50)], topics.GAIT_COMMAND: [make_qos(1, 1, 1, 5)]}
    with BagWriter(tmp_path / "b", max_bytes=200_000) as w:
        w.add_topic(topics.JOINT_STATES, topics.TOPIC_TYPES[topics.JOINT_STATES], qos[topics.JOINT_STATES])
        w.add_topic(topics.GAIT_COMMAND, topics.TOPIC_TYPES[topics.GAIT_COMMAND], qos[topics.GAIT_COMMAND])
        w.write(topics.GAIT_COMMAND, bt.WALL0, bt.gait_command("trot"))
        for t, d in _js_msgs(3000):
            w.write(topics.JOINT_STATES, t, d)
    files = sorted(p.name for p in (tmp_path / "b").glob("*.mcap"))
    assert len(files) >= 3 and files[0] == "b_0.mcap"
    with Reader(tmp_path / "b") as r:  # rosbags' own reader: counts, order, QoS, durations
        assert r.message_count == 3001
        assert r.duration == 2999 * 1_000_000 + 1
        conns = {c.topic: c for c in r.connections}
        assert conns[topics.GAIT_COMMAND].ext.offered_qos_profiles[0].durability.value == 1  # transient local
        stamps = [cdr_stamp_ns(d) for c, _, d in r.messages([conns[topics.JOINT_STATES]])]
    assert stamps == [k * 1_000_000 for k in range(3000)]
    # the MCAP reader of the mcap project decodes every file with the embedded definitions
    n = sum(1 for f in files for _ in read_ros2_messages(str(tmp_path / "b" / f)))
    assert n == 3001


def test_writer_split_by_duration_sqlite(tmp_path):
    with BagWriter(tmp_path / "b", storage="sqlite3", max_duration_s=0.5) as w:
        w.add_topic(topics.JOINT_STATES, topics.TOPIC_TYPES[topics.JOINT_STATES], bt.RELIABLE_VOLATILE)
        for t, d in _js_msgs(2000):
            w.write(topics.JOINT_STATES, t, d)
    assert len(list((tmp_path / "b").glob("*.db3"))) == 4
    with Bag(tmp_path / "b") as b:
        assert b.topics[topics.JOINT_STATES].count == 2000
        assert sum(1 for _ in b.messages()) == 2000


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_full_disk_leaves_a_readable_bag(tmp_path, storage):
    """A file-size limit (EFBIG, like ENOSPC an OSError) mid-recording: the bag is closed readable."""
    script = f"""
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (2_500_000, 2_500_000))
import numpy as np
import bag_testutil as bt
from multigait_control.bags.types import BagError
from multigait_control.bags.writer import BagWriter
w = BagWriter(sys.argv[1], storage={storage!r}).open()
w.add_topic('/joint_states', 'sensor_msgs/msg/JointState', bt.RELIABLE_VOLATILE)
z = np.zeros(12)
try:
    for k in range(100000):
        w.write('/joint_states', bt.WALL0 + k * 10**6, bt.joint_state(k * 10**6, z, z, z))
except BagError as e:
    print(e, file=sys.stderr)
    sys.exit(1)
"""
    p = bt.run_cli(["-c", script, str(tmp_path / "b")], cwd=bt.REPO / "test")
    assert p.returncode == 1, p.stderr
    assert "closed the bag readable" in p.stderr and "Traceback" not in p.stderr
    with Bag(tmp_path / "b") as b:
        n = b.topics[topics.JOINT_STATES].count
        stamps = [cdr_stamp_ns(d) for *_, d in b.messages()]
    assert n > 1000 and len(stamps) == n
    assert stamps == [k * 10**6 for k in range(n)]  # a prefix, nothing out of place


def test_analysis_of_synthetic_run(tmp_path):
    bag = bt.write_synthetic_run(tmp_path / "synth")
    with Bag(bag) as b:
        run = load_run(b)
    rep = analyze_run(run)
    S = bt.SYNTH
    assert rep["time_base"] == "clock"
    assert rep["gait_changes"] == 1 and rep["frequency_changes"] == 1
    got = [(round(x["t"], 6), x["kind"], x["from_gait"], x["to_gait"]) for x in rep["transitions"]]
    assert got == S["transitions"]
    t0, t1 = rep["transitions"]
    assert t0["ratio"] == pytest.approx(S["ratio_0"], rel=1e-6)
    assert t0["by_type"]["hip"] == pytest.approx(S["ratio_0_hip"], rel=1e-6)
    assert t0["by_type"]["thigh"] == pytest.approx(S["ratio_0_thigh"], rel=1e-6)
    assert t1["ratio"] == pytest.approx(S["ratio_1"], rel=1e-6)
    assert t1["to_freq"] == pytest.approx(2.4, rel=1e-5)
    seg = rep["segments"]
    assert len(seg) == 3 and [s["gait"] for s in seg] == ["walk", "trot", "trot"]
    assert seg[0]["cot"] == pytest.approx(S["cot_0"], rel=1e-9)
    assert seg[0]["rmse_vx"] == pytest.approx(S["rmse_0"], abs=1e-9)
    assert seg[1]["rmse_vx"] == pytest.approx(S["rmse_1"], abs=1e-9)
    # The segment's power breakdown is the same accounting: its |q_dot tau| is the segment's mean power.
    pw = seg[0]["power"]
    assert pw["abs_w"] == pytest.approx(seg[0]["mean_power_w"], abs=1e-3)
    assert pw["positive_w"] - pw["negative_w"] == pytest.approx(pw["abs_w"], abs=2e-3)
    assert sum(pw["per_joint_w"].values()) == pytest.approx(pw["abs_w"], abs=0.02)
    assert rep["ratio_summary"]["n"] == 2


@pytest.mark.parametrize("with_clock,sim_stamps,base", [(False, False, "joint_states"), (False, True, "sim")])
def test_analysis_time_bases(tmp_path, with_clock, sim_stamps, base):
    """Without /clock the /joint_states stamps map headerless messages; sim-time bags need no mapping."""
    with Bag(bt.write_synthetic_run(tmp_path / "s", with_clock, sim_stamps)) as b:
        rep = analyze_run(load_run(b))
    assert rep["time_base"] == base
    assert [round(x["t"], 6) for x in rep["transitions"]] == [2.0, 4.0]
    assert rep["transitions"][0]["ratio"] == pytest.approx(bt.SYNTH["ratio_0"], rel=1e-6)


def test_velocity_ratio_needs_both_windows():
    t = np.arange(0, 1.5, 0.002)
    assert velocity_ratio(t, np.ones((t.size, 12)), 0.2) is None


def test_analyze_cli_writes_json_and_plots(tmp_path):
    bag = bt.write_synthetic_run(tmp_path / "synth")
    p = bt.run_cli(["-m", "multigait_control.bags.analyze", str(bag), "-o", str(tmp_path / "out" / "analysis.json")])
    assert p.returncode == 0, p.stderr
    rep = json.loads((tmp_path / "out" / "analysis.json").read_text())
    assert rep["transitions"][0]["ratio"] == pytest.approx(2.0, rel=1e-6)
    pngs = sorted(x.name for x in (tmp_path / "out").glob("*.png"))
    assert pngs == ["ratios.png", "segments.png", "transition_000.png", "transition_001.png"]


def _corrupt_cases(tmp_path):
    good = bt.write_synthetic_run(tmp_path / "good")
    cases = {}
    trunc = bt.write_synthetic_run(tmp_path / "trunc")
    f = next(trunc.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    cases["truncated"] = trunc
    garbage = bt.write_synthetic_run(tmp_path / "garbage")
    (garbage / "metadata.yaml").write_text("rosbag2_bagfile_information: [::: not yaml\n\t}")
    cases["garbage metadata"] = garbage
    nofile = bt.write_synthetic_run(tmp_path / "nofile")
    next(nofile.glob("*.mcap")).unlink()
    cases["missing storage file"] = nofile
    cases["missing topics"] = bt.write_topic_bag(tmp_path / "cmdonly", {topics.CMD_VEL: [(bt.WALL0, bt.twist(0.5))]})
    cases["wrong type"] = bt.write_topic_bag(
        tmp_path / "wrongtype", {topics.JOINT_STATES: [(bt.WALL0, bt.twist(0.5))], topics.ODOM: [],
                                 topics.GAIT_COMMAND: []},
        types={topics.JOINT_STATES: "geometry_msgs/msg/Twist"})
    flipped = bt.write_synthetic_run(tmp_path / "flipped")
    f = next(flipped.glob("*.mcap"))
    raw = bytearray(f.read_bytes())
    raw[2000:60000] = bytes(58000)  # zeroed bytes inside the chunks: records no longer parse
    f.write_bytes(bytes(raw))
    cases["corrupt chunk"] = flipped
    cases["no bag"] = tmp_path / "does_not_exist"
    (tmp_path / "empty_dir").mkdir()
    cases["not a bag"] = tmp_path / "empty_dir"
    return good, cases


def test_analyze_bad_bags_exit_2_with_one_line(tmp_path):
    good, cases = _corrupt_cases(tmp_path)
    for name, path in cases.items():
        p = bt.run_cli(["-m", "multigait_control.bags.analyze", str(path), "-o", str(tmp_path / "o"), "--no-plots"])
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2, (name, p.returncode, p.stderr)
        assert len(lines) == 1 and lines[0].startswith("analyze: error: "), (name, p.stderr)
        assert "Traceback" not in p.stderr


def test_player_timing_rate_offset_and_loop(tmp_path):
    """The schedule without ROS: each publish at (t - t_first) / rate; offset skips; loop repeats."""
    msgs = [(bt.WALL0 + int(k * 7.3e6) + (k % 3) * 1_000_000, bt.clock(k)) for k in range(60)]
    bag = bt.write_topic_bag(tmp_path / "b", {topics.CLOCK: msgs})
    with Bag(bag) as b:
        got = []
        Player(b, PlayOptions(rate=2.0), lambda t, d: got.append((time.perf_counter(), d))).run(threading.Event())
        assert len(got) == 60
        want = (np.array([m[0] for m in msgs]) - msgs[0][0]) / 1e9 / 2.0
        err = np.abs((np.array([g[0] for g in got]) - got[0][0]) - want)
        assert np.median(err) < 1e-3
        got.clear()
        Player(b, PlayOptions(start_offset_s=0.2), lambda t, d: got.append(d)).run(threading.Event())
        assert [cdr_stamp_ns(d) for d in got] == [k for k, m in enumerate(msgs) if m[0] - msgs[0][0] >= 0.2e9]
        got.clear()
        stop = threading.Event()
        p = Player(b, PlayOptions(rate=20.0, loop=True), lambda t, d: (got.append(d), len(got) >= 150 and stop.set()))
        p.run(stop)
        assert p.loops >= 2 and len(got) >= 150
        with pytest.raises(BagError):
            Player(b, PlayOptions(topics=["/nope"]), print)


def test_redrive_schedule_on_bag_sim_time(tmp_path):
    bag = bt.write_synthetic_run(tmp_path / "s")
    with Bag(bag) as b:
        s = RedriveSchedule(b, with_gait_command=True, start_offset_s=1.0)
    assert s.time_base == "sim"
    first = s.pop_due(0.0)
    assert {t for t, _ in first} == {topics.CMD_VEL, topics.GAIT_COMMAND}  # the commands in force at 1.0 s
    due = s.pop_due(1.0 + 1e-6)  # the cmd_vel at 2.0 s of the bag is due 1 s after the start
    assert sum(1 for t, _ in due if t == topics.CMD_VEL) == 10
    assert s.next_due == pytest.approx(1.1, abs=1e-6)


def _applied_run(tmp_path, name: str, t0_ns: int = 0, first_slot: int = 0):
    """Applied commands every 20 ms from t0, gait commands received 7 ms into each 200 ms slot
    from ``first_slot``."""
    ms = 1_000_000
    applied = [(bt.WALL0 + t0_ns + k * 20 * ms, bt.twist_stamped(t0_ns + k * 20 * ms, 0.1 * k)) for k in range(50)]
    clock = [(bt.WALL0 + k * 20 * ms, bt.clock(k * 20 * ms)) for k in range(50)]
    gait = [(bt.WALL0 + k * 200 * ms + 7 * ms, bt.gait_command("walk" if k < 3 else "trot"))
            for k in range(first_slot, 5)]
    return bt.write_topic_bag(tmp_path / name, {topics.CMD_VEL_APPLIED: applied, topics.CLOCK: clock,
                                                topics.GAIT_COMMAND: gait})


def test_exact_redrive_schedule(tmp_path):
    with Bag(_applied_run(tmp_path, "run")) as b:
        s = ExactRedriveSchedule(b, lead_s=0.1)
    assert s.absolute and set(s.types) == {topics.CMD_VEL_STAMPED, topics.GAIT_COMMAND}
    first = s.pop_due(0.0)  # the stamped commands of [0, 0.1] s and the gait command of slot 0
    assert [t for t, _ in first].count(topics.CMD_VEL_STAMPED) == 6
    assert [t for t, _ in first].count(topics.GAIT_COMMAND) == 1
    assert s.next_due == pytest.approx(0.02)  # the command for t = 0.12 s, 0.1 s ahead of it
    later = s.pop_due(0.2)  # slot 0.2 s: received at 0.207 s, due when the live clock reaches 0.2
    assert [t for t, _ in later].count(topics.GAIT_COMMAND) == 1
    assert [cdr_stamp_ns(d) for t, d in later if t == topics.CMD_VEL_STAMPED][-1] == 300_000_000


def test_exact_redrive_refuses_what_it_cannot_reproduce(tmp_path):
    with Bag(_applied_run(tmp_path, "late", t0_ns=440_000_000)) as b, pytest.raises(BagError, match="from t=0"):
        ExactRedriveSchedule(b)
    # the recorded first tick ran without a gait command; a live lock-step policy waits for one
    with Bag(_applied_run(tmp_path, "no_gait0", first_slot=2)) as b, \
            pytest.raises(BagError, match="no /gait_command at t=0"):
        ExactRedriveSchedule(b)
    bag = bt.write_synthetic_run(tmp_path / "s")  # no /cmd_vel_applied
    with Bag(bag) as b, pytest.raises(BagError, match="/cmd_vel_applied"):
        ExactRedriveSchedule(b)
    p = bt.run_cli(["-m", "multigait_control.bags.replay", str(bag), "--exact"])
    assert p.returncode == 2 and "--exact needs --redrive" in p.stderr and "Traceback" not in p.stderr
    p = bt.run_cli(["-m", "multigait_control.bags.replay", str(bag), "--redrive", "--exact"])
    assert p.returncode == 2 and "/cmd_vel_applied" in p.stderr and "Traceback" not in p.stderr
    # a good bag but no live stack: nothing goes out unheard (the live policy would wait for it for ever)
    p = bt.run_cli(["-m", "multigait_control.bags.replay", str(_applied_run(tmp_path, "good")), "--redrive",
                    "--exact", "--clock-timeout", "1"])
    assert p.returncode == 2 and "no subscriber on /cmd_vel_stamped, /gait_command" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def test_recorded_stamp_helpers():
    assert cdr_stamp_ns(bt.clock(3 * NS + 17)) == 3 * NS + 17
    assert cdr_stamp_ns(bt.joint_state(5, np.zeros(12), np.zeros(12), np.zeros(12))) == 5
