"""stack.cpu: CPU seconds per sim second of the stack's processes, and the machine's shares."""

import os
import subprocess
import sys
import time

import pytest

from multigait_control.stack import cpu
from multigait_control.stack.cpu import CpuMeter, MachineSample, machine_shares

linux = pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="reads /proc")


def test_machine_shares_split_all_cpu_time_into_busy_steal_and_idle():
    a = MachineSample(total=1000, idle=400, steal=10)
    b = MachineSample(total=1400, idle=420, steal=110)  # 400 jiffies: 20 idle, 100 stolen, 280 busy
    s = machine_shares(a, b)
    assert s == pytest.approx({"busy": 0.7, "steal": 0.25, "idle": 0.05})
    assert machine_shares(b, b) is None


@linux
def test_process_cpu_s_counts_this_process_work_and_not_its_sleep():
    pid = os.getpid()
    c0 = cpu.process_cpu_s(pid)
    time.sleep(0.3)
    c1 = cpu.process_cpu_s(pid)
    t = time.process_time()
    while time.process_time() - t < 0.3:
        pass
    c2 = cpu.process_cpu_s(pid)
    assert c1 - c0 < 0.1 and c2 - c1 >= 0.25
    assert cpu.process_cpu_s(2**22 + 12345) is None  # beyond pid_max: no such process


@linux
def test_meter_reports_cpu_per_sim_second_and_none_for_a_restarted_process(monkeypatch):
    busy = subprocess.Popen([sys.executable, "-c", "import time\nt=time.process_time()\n"
                             "while time.process_time()-t<0.6: pass\nprint('done', flush=True)\ntime.sleep(30)"],
                            stdout=subprocess.PIPE, text=True)
    idle = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        m = CpuMeter()
        with pytest.raises(RuntimeError):
            m.stop({}, 0.0)
        m.start({"busy": busy.pid, "idle": idle.pid, "restarted": idle.pid}, sim_s=10.0)
        assert m.started
        assert busy.stdout.readline() == "done\n"  # however long a loaded machine takes
        r = m.stop({"busy": busy.pid, "idle": idle.pid, "restarted": busy.pid}, sim_s=12.0)
    finally:
        busy.kill()
        idle.kill()
    assert r["sim_s"] == 2.0 and r["cores"] == os.cpu_count()
    # the busy child worked 0.6 s after its start-up, over 2 s of sim time
    assert 0.29 < r["per_sim_s"]["busy"] < 0.45, r
    assert r["per_sim_s"]["idle"] < 0.1 and r["per_sim_s"]["restarted"] is None  # its start-up only
    assert r["machine"] is not None and 0 <= r["machine"]["idle"] <= 1
    assert r["saturated"] == (r["machine"]["idle"] < cpu.SATURATED_IDLE_SHARE)
