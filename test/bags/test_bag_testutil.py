"""The test helpers' own contract: waiting for a process's stderr lines."""

from __future__ import annotations

import signal
import time

import bag_testutil as bt
import pytest


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


BURST = ("import sys, time\n"
         "sys.stderr.write('a: 1\\nb: 2\\nc: 3\\npartial'); sys.stderr.flush()\n"
         "time.sleep(30)\n")


def test_wait_for_line_sees_every_line_of_one_burst():
    # three lines in one write: each must be found without further output from the process
    p = bt.start(["-c", BURST])
    t0 = time.monotonic()
    for needle in ("a: 1", "b: 2", "c: 3"):
        bt.wait_for_line(p, needle, timeout=10)
    assert time.monotonic() - t0 < 5
    with pytest.raises(AssertionError, match="no 'partial'"):
        bt.wait_for_line(p, "partial", timeout=0.5)  # not a line until its newline
    code, _, err = bt.stop(p, signal.SIGTERM)
    assert code == -signal.SIGTERM and err.startswith("partial")


def test_wait_for_line_reports_an_exit_with_its_output():
    p = bt.start(["-c", "import sys; sys.stderr.write('boom\\n'); sys.exit(3)"])
    with pytest.raises(AssertionError, match="exited 3 before 'never'.*boom"):
        bt.wait_for_line(p, "never", timeout=10)


def test_wait_for_line_finds_the_last_line_of_a_process_that_exited():
    p = bt.start(["-c", "import sys; sys.stderr.write('first\\ndone: 7')"])
    p.wait(timeout=10)
    assert any("done: 7" in line for line in bt.wait_for_line(p, "done: 7", timeout=10))
