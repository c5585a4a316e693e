"""core.ros_domain: concurrent processes never get the same ROS domain, whatever their ids."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from multigait_control.core.ros_domain import LOCK_DIR, NoFreeDomain, process_domain, release_domain, reserve_domain


def holder(code: str, env: dict | None = None) -> tuple[subprocess.Popen, int]:
    """A Python process that runs ``code`` (which prints a domain id), then holds on until its
    stdin closes. Returns it and the id it printed."""
    p = subprocess.Popen([sys.executable, "-c", f"{code}\nimport sys; sys.stdin.read()"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True, env=env)
    line = p.stdout.readline()
    assert line.strip().isdigit(), (line, p.wait(10))
    return p, int(line)


def reserving(lock_dir, start: int, first: int = 10, last: int = 15) -> str:
    return ("from multigait_control.core.ros_domain import reserve_domain\n"
            f"print(reserve_domain(start={start}, first={first}, last={last}, lock_dir={str(lock_dir)!r}), flush=True)")


def end(procs) -> None:
    for p in procs:
        p.stdin.close()
        p.wait(10)


def test_processes_that_would_pick_the_same_id_get_distinct_ones(tmp_path):
    # what 10 + pid % 80 did for two pids equal modulo 80: the same start for every process
    procs = [subprocess.Popen([sys.executable, "-c", reserving(tmp_path, start=12) + "\nimport sys; sys.stdin.read()"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for _ in range(6)]
    try:
        ids = [int(p.stdout.readline()) for p in procs]
        assert sorted(ids) == [10, 11, 12, 13, 14, 15]
        with pytest.raises(NoFreeDomain):
            reserve_domain(start=12, first=10, last=15, lock_dir=tmp_path)
    finally:
        end(procs)


def test_a_domain_is_free_again_when_its_holder_ends(tmp_path):
    p, held = holder(reserving(tmp_path, start=11))
    assert held == 11
    mine = reserve_domain(start=11, first=10, last=15, lock_dir=tmp_path)
    assert mine == 12
    p.kill()  # however it ends, the kernel drops its lock
    p.wait(10)
    again = reserve_domain(start=11, first=10, last=15, lock_dir=tmp_path)
    assert again == 11
    release_domain(mine, tmp_path)
    release_domain(again, tmp_path)
    assert reserve_domain(start=12, first=10, last=15, lock_dir=tmp_path) == 12
    release_domain(12, tmp_path)


def test_one_private_domain_per_process_and_conftest_holds_it():
    mine = process_domain()
    assert process_domain() == mine == int(os.environ["ROS_DOMAIN_ID"])  # conftest reserved it
    assert (LOCK_DIR / f"{mine}.lock").exists()
    # another process asking for this very id is given another
    p, other = holder("from multigait_control.core.ros_domain import reserve_domain\n"
                      f"print(reserve_domain(start={mine}), flush=True)")
    try:
        assert other != mine
    finally:
        end([p])


def test_bringup_started_beside_this_process_takes_another_domain():
    # a bring-up with no ROS_DOMAIN_ID whose pid equals this process's modulo 80 (here: the same
    # pid) took 10 + pid % 80, this process's domain under the old conftest
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    code = (f"import os; os.getpid = lambda: {os.getpid()}\n"
            "from multigait_control.stack.bringup import private_env\n"
            "print(private_env(None)['ROS_DOMAIN_ID'], flush=True)")
    p, theirs = holder(code, env=env)
    try:
        assert theirs != int(os.environ["ROS_DOMAIN_ID"])
        # and a child that inherits ROS_DOMAIN_ID shares its parent's domain
        q, inherited = holder(code.replace(f"os.getpid = lambda: {os.getpid()}", "pass"))
        end([q])
        assert inherited == int(os.environ["ROS_DOMAIN_ID"])
    finally:
        end([p])
