"""CPU time: what each process of the stack spends per second of sim time, and what the machine gave.

A real-time check that only compares sim time with wall time cannot tell a stack too slow for
its machine from a machine that did not run it: on a shared 2-core VM the host takes CPU as
steal time, and other jobs take the rest. These figures separate the two causes:

- ``per_sim_s``: CPU seconds (user + system, all threads) each process spent per second of sim
  time advanced. It does not depend on the wall clock, so a loaded machine changes it little;
  the stack keeps real time on a machine that gives it this much CPU.
- ``machine``: the shares of all CPUs' time over the same interval that were busy, stolen by
  the host and idle (``/proc/stat``). An idle share near zero means the machine had no CPU
  left to give, whoever took it.

Linux only (``/proc``); elsewhere every figure is None.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
#: A machine whose idle share over an interval was under this had no CPU left to give.
SATURATED_IDLE_SHARE = 0.1


def process_cpu_s(pid: int) -> float | None:
    """User + system CPU time (s) of process ``pid`` and all its threads so far; None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            stat = f.read()
    except OSError:
        return None
    # the command name (field 2) may hold spaces and parentheses: fields resume after the last ')'
    fields = stat[stat.rindex(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


@dataclass(frozen=True)
class MachineSample:
    """The summed time counters (jiffies) of all CPUs, as in the ``cpu`` line of ``/proc/stat``."""

    total: int
    idle: int
    steal: int


def machine_sample() -> MachineSample | None:
    """All CPUs' counters now; None without ``/proc/stat``."""
    try:
        with open("/proc/stat") as f:
            head = f.readline().split()
    except OSError:
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice, already inside user and nice]
    v = [int(x) for x in head[1:9]]
    return MachineSample(total=sum(v), idle=v[3] + v[4], steal=v[7])


def machine_shares(a: MachineSample, b: MachineSample) -> dict[str, float] | None:
    """Shares (0-1) of all CPUs' time between samples ``a`` and ``b``: busy (work of any
    process), steal (taken by the host) and idle (iowait included); None for no time between."""
    total = b.total - a.total
    if total <= 0:
        return None
    idle, steal = (b.idle - a.idle) / total, (b.steal - a.steal) / total
    return {"busy": 1.0 - idle - steal, "steal": steal, "idle": idle}


class CpuMeter:
    """CPU per sim second of named processes, and the machine's shares, between ``start`` and ``stop``.

    Both take the processes as {name: pid} and the sim time (s) advanced so far. A process
    whose pid changed between the two (restarted) or that is gone has no figure (None).
    """

    def __init__(self) -> None:
        self._start: tuple[dict[str, tuple[int, float | None]], float, MachineSample | None] | None = None

    def start(self, pids: dict[str, int], sim_s: float) -> None:
        self._start = ({n: (p, process_cpu_s(p)) for n, p in pids.items()}, sim_s, machine_sample())

    @property
    def started(self) -> bool:
        return self._start is not None

    def stop(self, pids: dict[str, int], sim_s: float) -> dict:
        """{"sim_s": sim time measured over, "cores": CPUs, "per_sim_s": {name: CPU s / sim s or None},
        "machine": machine_shares or None, "saturated": idle share under SATURATED_IDLE_SHARE}."""
        if self._start is None:
            raise RuntimeError("CpuMeter.stop before start")
        procs0, sim0, m0 = self._start
        m1, span = machine_sample(), sim_s - sim0
        per: dict[str, float | None] = {}
        for name, (pid0, cpu0) in procs0.items():
            cpu1 = process_cpu_s(pid0) if pids.get(name) == pid0 else None
            per[name] = (cpu1 - cpu0) / span if cpu0 is not None and cpu1 is not None and span > 0 else None
        shares = machine_shares(m0, m1) if m0 is not None and m1 is not None else None
        return {"sim_s": span, "cores": os.cpu_count(), "per_sim_s": per, "machine": shares,
                "saturated": shares is not None and shares["idle"] < SATURATED_IDLE_SHARE}
