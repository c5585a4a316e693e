"""Section 4.2's metrics (evaluation.paper_metrics, paper_report) against hand-worked numbers."""

import numpy as np
import pytest

from multigait_control.core import metrics
from multigait_control.core.metrics import joint_velocity_ratio
from multigait_control.evaluation import paper_report as RP
from multigait_control.evaluation.paper_metrics import JOINT_GROUPS, SweepStats, TrialTracker
from multigait_control.evaluation.protocol import jump_commands
from multigait_msgs_py.gait_table import FSM_TABLE

G = metrics.GRAVITY


def ev(v, fell, abs_w, net_w, mass=10.0, contact=None, swing=None):
    n = len(v)
    return {"lin_vel_b": np.c_[v, np.zeros(n), np.zeros(n)], "fell": np.asarray(fell, bool),
            "power_abs": np.asarray(abs_w, float), "power_net": np.asarray(net_w, float), "mass": np.full(n, mass),
            "contact": np.zeros((n, 4), bool) if contact is None else np.asarray(contact, bool),
            "swing": swing}


def test_rmse_failures_and_contact_error_by_hand():
    s = SweepStats(2)
    cmd = np.array([1.0, 0.6])
    half = np.array([[1, 0, 1, 0], [1, 1, 1, 1]], float)  # expected swing: robot 1 expects all feet up
    s.update(ev([9.0, 9.0], [0, 0], [0, 0], [0, 0], swing=half), cmd, measure=False)  # settling: not measured
    s.update(ev([1.0, 0.5], [0, 0], [100, 50], [40, 50], contact=[[1, 1, 1, 1]] * 2, swing=half), cmd)
    s.update(ev([1.2, 0.0], [0, 1], [100, 99], [40, 99], contact=[[1, 1, 1, 1]] * 2, swing=half), cmd)
    r = s.result(duration=4.0)
    assert r["tracking_rmse"][0] == pytest.approx(np.sqrt((0.0 + 0.2**2) / 2))
    assert r["tracking_rmse"][1] == pytest.approx(0.1)  # the step it fell on is not measured
    assert r["failure_rate"] == [0.0, 0.25]
    assert r["measured_steps"] == [2, 1]
    assert r["mean_speed"] == pytest.approx([1.1, 0.5])
    assert r["contact_error"] == pytest.approx([0.5, 1.0])  # |contact - (1 - swing)| over feet


def test_both_cot_readings_by_hand():
    qd = np.zeros(12)
    tau = np.zeros(12)
    qd[[0, 1, 2]] = [1.0, -1.0, 2.0]
    tau[[0, 1, 2]] = [10.0, 10.0, -5.0]  # joint powers +10, -10, -10 W
    terms = metrics.joint_power_terms(qd, tau)
    assert terms["abs"] == pytest.approx(30.0) and terms["net_abs"] == pytest.approx(10.0)
    s = SweepStats(1)
    for _ in range(3):
        s.update(ev([0.5], [0], [terms["abs"]], [terms["net_abs"]], mass=12.0), np.array([0.5]))
    r = s.result(duration=1.0)
    assert r["cot"][0] == pytest.approx(30.0 / (12.0 * G * 0.5))  # summed absolute joint powers (text)
    assert r["cot_net"][0] == pytest.approx(10.0 / (12.0 * G * 0.5))  # |q_dot^T tau| (eqs. 15, 24)
    slow = SweepStats(1)
    slow.update(ev([0.02], [0], [30.0], [10.0]), np.array([0.0]))
    assert slow.result(1.0)["cot"][0] == pytest.approx(30.0 / (10.0 * G * metrics.COT_SPEED_FLOOR))
    assert slow.result(1.0)["contact_error"] == [None]  # no schedule, no contact error


def test_gait_switches_counted_over_measured_steps_by_hand():
    s = SweepStats(3)
    cmd = np.zeros(3)
    seq = [([2, 0, 1], False, [0, 0, 0]),  # settling: not counted
           ([0, 0, 1], True, [0, 0, 0]),
           ([1, 0, 1], True, [0, 0, 0]),  # robot 0 switches
           ([0, 0, 2], True, [0, 0, 1]),  # robot 0 switches back; robot 2 falls on a new gait: not counted
           ([0, 0, 1], True, [0, 0, 0])]  # robot 2's count starts afresh after its fall
    for gait, measure, fell in seq:
        e = ev([0.0] * 3, fell, [1.0] * 3, [1.0] * 3)
        e["gait"] = np.array(gait)
        s.update(e, cmd, measure)
    assert s.result(1.0)["gait_switches"] == [2, 0, 0]
    none = SweepStats(1)
    none.update(ev([0.0], [0], [1.0], [1.0]), np.zeros(1))
    assert none.result(1.0)["gait_switches"] == [None]


def test_tsr_by_hand():
    tr = TrialTracker(np.full(5, 10.0), limit_s=60.0)
    # A crosses at 30 s; B falls at 5 s; C is at 9 m when time runs out; D crosses at 20 s and
    # falls afterwards (still a success); E crosses at 61 s (too late)
    x = {5.0: [4, 3, 2, 7, 1], 20.0: [8, 3, 5, 10.5, 4], 30.0: [10.0, 3, 7, 12, 6], 60.0: [12, 3, 9, 13, 9.9],
         61.0: [12, 3, 9, 13, 10.2]}
    fell = {5.0: [0, 1, 0, 0, 0], 20.0: [0, 0, 0, 0, 0], 30.0: [0, 0, 0, 1, 0], 60.0: [0] * 5, 61.0: [0] * 5}
    for t in x:
        tr.update(t, np.array(x[t], float), np.array(fell[t], bool))
    assert tr.success.tolist() == [True, False, False, True, False]
    assert tr.tsr() == pytest.approx(0.4)
    assert tr.crossed_at[0] == 30.0 and tr.fell_at[1] == 5.0 and np.isnan(tr.fell_at[3])


def test_joint_velocity_ratio_by_hand():
    dt = 0.02
    qd = np.zeros((200, 12))
    qd[:, 0] = 1.0  # the FR hip
    qd[30, 0] = -6.0  # a spike in the first second after the switch at sample 25
    qd[100, 2] = 3.0  # the FR calf in the second second
    assert joint_velocity_ratio(qd, 25, dt) == pytest.approx(6.0 / 3.0)
    assert joint_velocity_ratio(qd, 25, dt, joints=JOINT_GROUPS["hip"]) == pytest.approx(6.0)
    assert joint_velocity_ratio(qd, 25, dt, joints=JOINT_GROUPS["calf"]) == pytest.approx(0.0 / 3.0)
    assert np.isnan(joint_velocity_ratio(qd, 120, dt))  # the trace ends inside the second window
    assert JOINT_GROUPS["hip"].tolist() == [0, 3, 6, 9] and JOINT_GROUPS["calf"].tolist() == [2, 5, 8, 11]


def test_every_jump_asks_the_fsm_for_another_gait():
    rng = np.random.default_rng(0)
    cur = rng.uniform(0.0, 3.0, 500)
    new = jump_commands(rng, cur, (0.0, 3.0))
    gait = lambda v: FSM_TABLE[max(i for i, b in enumerate(FSM_TABLE) if b.low <= v)].gait  # noqa: E731
    assert all(gait(a) != gait(b) for a, b in zip(cur, new, strict=True))
    assert new.min() >= 0.0 and new.max() <= 3.0


def test_report_cells_show_seeds_and_missing_columns():
    assert RP.fmt([0.5]) == "0.5000"
    assert RP.fmt([0.4, 0.6]) == "0.5000 ± 0.1000"  # two seeds: mean and half their spread
    assert RP.fmt([None]) == "n/a"
    run = {"flat": {"rmse": {"0.9": {"tracking_rmse": 0.08, "cot": 0.5, "cot_net": 0.2}}, "cot_avg": 0.6,
                    "cot_net_avg": 0.3}, "tsr": {"gaps": {"tsr": 0.95}}}
    c = RP.cells([run, run])
    assert c["rmse_M"] == [0.08, 0.08] and c["cot_at_0.9"] == [0.5, 0.5] and c["tsr_gaps"] == [0.95, 0.95]
    record = {"columns": {"trot_2.4": {"label": "Trot 2.4 Hz", "available": True, "runs": [run]},
                          "selector": {"label": "Ours", "available": False, "reason": "no selector.pt"}},
              "protocol": {"duration": 40.0, "step": 0.02, "command_noise": 0.1, "tsr_trials": 20,
                           "tsr_limit_s": 60.0, "safety_switches": 2000}, "quick": False, "seed": 1,
              "table7_ours": "fsm"}
    t6 = RP.table6(record)
    assert "0.0800 (0.0860)" in t6 and "0.95 (1.00)" in t6 and "0.6000 (0.6041)" in t6 and "0.3000 (0.6041)" in t6
    assert "Ours (selector): not available: no selector.pt" in t6
    assert "n/a / n/a (0.8059)" in RP.table7(record)


def test_union_cot_compares_the_multigait_columns_on_one_set_of_commands():
    def flat(cmd, cot, rng):
        return {"flat": {"sweep": {"command": cmd, "cot": cot, "cot_net": [x / 2 for x in cot]},
                         "feasible_range": rng}}

    cmd = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
    record = {"columns": {
        "walk_0.8": {"runs": [flat(cmd, [1] * 6, [0.0, 0.5])]},
        "gallop_3.2": {"runs": [flat(cmd, [1] * 6, [1.5, 2.0])]},
        "trot_2.4": {"runs": [flat(cmd, [1] * 6, None)]},  # no range: adds nothing
        "fsm": {"label": "FSM", "runs": [flat(cmd, [1.0, 2.0, 9.0, 3.0, 4.0, 9.0], [0.0, 1.5])]},
        "selector": {"label": "Ours", "runs": [flat(cmd, [1.0, 1.0, 9.0, 3.0, 3.0, 9.0], [0.0, 2.5])]}}}
    u = RP.union_cot(record)
    # the union {0, 0.5} and {1.5, 2.0}: 1.0 and 2.5 m/s are outside it
    assert u["fsm"] == [{"cot": 2.5, "cot_net": 1.25, "commands": 4, "feasible_share": 0.75}]
    assert u["selector"][0]["cot"] == 2.0 and u["selector"][0]["feasible_share"] == 1.0
    assert "Selector / FSM: 0.800" in RP.union_table(record)
    record["columns"]["selector"]["runs"].append(flat(cmd, [2.0, 2.0, 9.0, 3.0, 3.0, 9.0], [0.0, 2.5]))
    table = RP.union_table(record)
    assert "Selector / FSM: 0.800 (seed 1), 1.000 (seed 2); mean 0.900" in table
    assert "| Ours seed 2 | 2.5000 / 1.2500 | 4 | 100 % |" in table


def test_tsr_failures_tell_falls_from_time_outs():
    tsr = {"fractal": {"tsr": 0.25, "fell_at_s": [3.0, None, None, None], "crossed_at_s": [None, 20.0, None, None]}}
    record = {"columns": {"trot_2.4": {"runs": [{"tsr": tsr}]}}}
    table = RP.tsr_failures(record)
    assert "| Trot 2.4 Hz | 1 / 2 | n/a | n/a | n/a | n/a |" in table
    assert RP.tsr_failures({"columns": {}}) == ""


def test_safety_summary_gives_median_and_tail_of_the_ratios():
    record = {"columns": {"fsm": {"label": "FSM", "runs": [{"safety": {"ratio": [0.5, 1.0, 1.5, 2.0, 3.0],
                                                                      "falls_in_window": 1,
                                                                      "command_range": [0.0, 2.48]}}]}}}
    assert "| FSM | 0.00-2.48 | 5 | 1.500 | 2.600 | 60 % | 1 |" in RP.safety_summary(record)
    assert RP.safety_summary({"columns": {}}) == ""


def test_the_safety_span_is_the_union_of_the_single_gaits_feasible_ranges():
    def run(rng):
        return {"flat": {"feasible_range": rng}}

    record = {"columns": {"walk_0.8": {"runs": [run([0.0, 0.66]), run(None)]}, "trot_2.4": {"runs": [run([0.1, 0.92])]},
                          "gallop_3.2": {"runs": [run([0.7, 2.48])]}, "fsm": {"runs": [run([0.0, 0.84])]}}}
    assert RP.union_span(record) == (0.0, 2.48)  # the FSM's own range plays no part
    assert RP.union_span({"columns": {"fsm": {"runs": [run([0.0, 0.84])]}}}) is None


def test_boundary_switches_average_the_commands_near_each_fsm_switching_speed():
    cmd = [0.2, 0.3, 0.38, 0.46, 0.6, 0.85, 1.0, 2.0, 2.2]
    fsm = [0, 4, 6, 2, 0, 3, 0, 0, 0]
    sel = [0, 1, 1, 1, 0, 1, 0, 2, 9]  # 2.2 m/s is more than 0.1 m/s from 2.0: not counted
    record = {"protocol": {"duration": 40.0, "command_noise": 0.1}, "columns": {
        "fsm": {"label": "FSM", "runs": [{"flat": {"sweep": {"command": cmd, "gait_switches": fsm}}}]},
        "selector": {"label": "Ours", "runs": [{"flat": {"sweep": {"command": cmd, "gait_switches": sel}}}]}}}
    assert RP.FSM_BOUNDARIES == (0.38, 0.85, 2.0)
    b = RP.boundary_switches(record)
    assert b["fsm"] == [{0.38: pytest.approx(4.0), 0.85: 3.0, 2.0: 0.0}]
    assert b["selector"] == [{0.38: 1.0, 0.85: 1.0, 2.0: 2.0}]
    assert "| FSM | 4.0 | 3.0 | 0.0 |" in RP.boundary_table(record)
    record["columns"]["selector"]["runs"].append({"flat": {"sweep": {"command": cmd, "gait_switches": fsm}}})
    table = RP.boundary_table(record)  # every seed its row
    assert "| Ours seed 1 | 1.0 | 1.0 | 2.0 |" in table and "| Ours seed 2 | 4.0 | 3.0 | 0.0 |" in table
    old = {"protocol": record["protocol"], "columns": {"fsm": {"runs": [{"flat": {"sweep": {"command": cmd}}}]}}}
    assert RP.boundary_table(old) == ""  # a record from before the count: no table


def test_the_safety_range_is_the_common_one_where_it_can_ask_for_a_switch():
    from types import SimpleNamespace

    from multigait_control.evaluation import protocol as P

    col = SimpleNamespace(sweep=(0.0, 3.0))
    assert P.safety_range(col, (0.0, 0.84), (0.0, 2.48)) == ((0.0, 2.48), "the union of the single gaits' "
                                                                          "feasible ranges")
    assert P.safety_range(col, (0.0, 0.84), (0.0, 0.3)) == ((0.0, 0.84), "the column's own feasible range")
    assert P.safety_range(col, (1.3, 1.9), None) == ((0.0, 3.0), "the column's sweep")  # one Table 5 gait
