"""Bring-up puts the control loop (sim, policy, selector) first under load: StackConfig.loop_nice."""

import os
import subprocess
import sys

import pytest

from multigait_control.stack import bringup
from multigait_control.stack.bringup import Stack, autogroup_nice, set_priority
from multigait_control.stack.config import StackConfig

SLEEPER = [sys.executable, "-c", "import time; time.sleep(30)"]
#: a nice above this process's own, which needs no privilege wherever the tests run
HIGHER = min(os.getpriority(os.PRIO_PROCESS, 0) + 5, 19)


def test_set_priority_sets_the_process_its_threads_and_its_own_autogroup():
    p = subprocess.Popen(SLEEPER, start_new_session=True)
    try:
        mine = autogroup_nice(os.getpid())
        assert set_priority(p.pid, HIGHER) is None
        assert os.getpriority(os.PRIO_PROCESS, p.pid) == HIGHER
        assert autogroup_nice(p.pid) in (HIGHER, None)
        assert autogroup_nice(os.getpid()) == mine  # this process, in another session, keeps its own
    finally:
        p.kill()
        p.wait()
    assert set_priority(p.pid, HIGHER) is not None  # gone: says why, raises nothing


def test_a_process_in_the_root_group_gets_its_task_nice_and_no_group_write(monkeypatch):
    # PID 1 and a session that never called setsid (CI under a container's init) read an
    # empty /proc/<pid>/autogroup; the kernel refuses a write there (EINVAL)
    p = subprocess.Popen(SLEEPER, start_new_session=True)
    try:
        before = autogroup_nice(p.pid)
        monkeypatch.setattr(bringup, "autogroup_nice", lambda pid: None)
        assert set_priority(p.pid, HIGHER) is None
        assert os.getpriority(os.PRIO_PROCESS, p.pid) == HIGHER
        monkeypatch.undo()
        assert autogroup_nice(p.pid) == before
    finally:
        p.kill()
        p.wait()


def test_stack_gives_loop_nice_to_the_loop_processes_only(monkeypatch):
    names = ("sim", "policy", "selector", "profile")
    monkeypatch.setattr(bringup, "commands", lambda cfg: dict.fromkeys(names, SLEEPER))
    mine = os.getpriority(os.PRIO_PROCESS, 0)
    with Stack(StackConfig(loop_nice=HIGHER), quiet=True) as stack:
        got = {n: os.getpriority(os.PRIO_PROCESS, p.pid) for n, p in stack.procs.items()}
        groups = {n: autogroup_nice(p.pid) for n, p in stack.procs.items()}
    assert got == {"sim": HIGHER, "policy": HIGHER, "selector": HIGHER, "profile": mine}
    assert all(groups[n] in (HIGHER, None) for n in ("sim", "policy", "selector"))
    for cfg in (StackConfig(loop_nice=0), StackConfig(mode="lockstep", loop_nice=HIGHER)):
        # a lock-step sim has no deadline: a higher priority would let it outrun its listeners
        with Stack(cfg, quiet=True) as stack:
            assert {os.getpriority(os.PRIO_PROCESS, p.pid) for p in stack.procs.values()} == {mine}


def test_a_loop_nice_the_user_may_not_set_warns_once_and_the_stack_runs(monkeypatch, capsys):
    monkeypatch.setattr(bringup, "commands", lambda cfg: dict.fromkeys(("sim", "policy"), SLEEPER))
    monkeypatch.setattr(bringup, "set_priority", lambda pid, nice: "PermissionError: not permitted")
    with Stack(StackConfig(loop_nice=-10), quiet=True) as stack:
        assert not stack.dead()
    err = capsys.readouterr().err
    assert err.count("could not set nice -10") == 1 and "--loop-nice 0" in err


@pytest.mark.skipif(os.geteuid() != 0, reason="a negative nice needs CAP_SYS_NICE")
def test_the_default_loop_nice_raises_the_loop_above_other_sessions(monkeypatch):
    monkeypatch.setattr(bringup, "commands", lambda cfg: {"sim": SLEEPER})
    with Stack(StackConfig(), quiet=True) as stack:
        pid = stack.procs["sim"].pid
        assert os.getpriority(os.PRIO_PROCESS, pid) == StackConfig.loop_nice < 0
        assert autogroup_nice(pid) in (StackConfig.loop_nice, None)


def test_loop_nice_is_a_flag_and_is_checked():
    cfg = StackConfig.from_args(bringup.parse_args(["--loop-nice", "3"]))
    assert cfg.loop_nice == 3
    with pytest.raises(ValueError, match="loop_nice"):
        StackConfig(loop_nice=-21)
