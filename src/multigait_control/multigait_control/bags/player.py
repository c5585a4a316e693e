"""The timing of ``replay`` (no ROS: publishing is a callback): the player and the re-drive schedules."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from multigait_control.bags.reader import Bag, map_to_sim, sim_time_reference
from multigait_control.bags.types import NS, STAMP_KEY, BagError, cdr_stamp_ns
from multigait_msgs_py import topics


# ------------------------------------------------------------------ replay timing
@dataclass
class PlayOptions:
    """``rate`` (playback speed factor), ``start_offset_s`` (skip this much of the bag's start),
    ``loop`` (repeat until stopped), ``topics`` (None: all)."""

    rate: float = 1.0
    start_offset_s: float = 0.0
    loop: bool = False
    topics: list[str] | None = None


def precise_sleep_until(deadline: float, stop: threading.Event | None = None) -> bool:
    """Sleep until ``time.perf_counter() >= deadline``; False if ``stop`` was set first.

    One OS sleep to the deadline (in slices of at most 50 ms, to see ``stop``), no spin: Linux
    wakes a sleeper within its timer slack (50 us) of the deadline (measured: 0.05 ms median
    lateness), and a spinning player is a CPU-bound task that a busy machine preempts for a whole
    slice. With a 1.5 ms spin before each message the player used 10 % of a core at rate 2 and
    sent 10 % of its intervals 1.8 ms or more off beside other sessions' load (~12 on 2
    cores); sleeping, 1 % and 0.02 ms.
    """
    while True:
        left = deadline - time.perf_counter()
        if stop is not None and stop.is_set():
            return False
        if left <= 0:
            return True
        time.sleep(min(left, 0.05))


class Player:
    """Republishes a bag's messages with their recorded timing, like ``ros2 bag play``.

    ``publish(topic, data)`` is called for each message at wall time
    ``t_start + (t_msg - t_first) / rate`` where ``t_first`` is the bag start plus
    ``start_offset_s``. Messages are preloaded into memory (bag reading would add jitter of
    a chunk's parse time, ~ms, to the schedule) in one pass per loop.
    """

    def __init__(self, bag: Bag, options: PlayOptions, publish: Callable[[str, bytes], None]):
        if not options.rate > 0:
            raise BagError(f"--rate must be > 0, got {options.rate}")
        if options.start_offset_s < 0:
            raise BagError(f"--start-offset must be >= 0, got {options.start_offset_s}")
        if options.topics is not None:
            unknown = [t for t in options.topics if t not in bag.topics]
            if unknown:
                raise BagError(f"bag {bag.path} has no {', '.join(unknown)} (it has {', '.join(sorted(bag.topics))})")
        self.bag, self.options, self.publish = bag, options, publish
        self.published = 0
        self.loops = 0

    def load(self) -> list[tuple[str, int, bytes]]:
        start = self.bag.start_ns + int(round(self.options.start_offset_s * NS))
        return [(t, ts, d) for t, _, ts, d in self.bag.messages(self.options.topics, start_ns=start)]

    def run(self, stop: threading.Event) -> int:
        """Play (and loop) until done or ``stop`` is set; return the number of messages published."""
        msgs = self.load()
        if not msgs:
            return 0
        # with no offset the first message is the origin (robust to a start time missing from metadata)
        base = self.bag.start_ns + int(round(self.options.start_offset_s * NS)) if self.options.start_offset_s \
            else msgs[0][1]
        while not stop.is_set():
            t0 = time.perf_counter()
            for topic, ts, data in msgs:
                if not precise_sleep_until(t0 + (ts - base) / NS / self.options.rate, stop):
                    return self.published
                self.publish(topic, data)
                self.published += 1
            self.loops += 1
            if not self.options.loop:
                break
            base = msgs[0][1]  # later loops start right away with the first message
        return self.published


class RedriveSchedule:
    """Re-drive: the bag's /cmd_vel (and optionally /gait_command) on the bag's sim-time axis.

    ``pop_due(elapsed_s)`` returns the messages whose offset from the start (bag sim time of
    the bag's first reference sample plus ``start_offset_s``), divided by ``rate``, is at most
    ``elapsed_s`` of the live stack's sim time (or wall time when it has no /clock). The
    newest message of each topic before the start offset is due at once, so the command in
    force at the offset applies from the beginning.
    """

    def __init__(self, bag: Bag, with_gait_command: bool = False, rate: float = 1.0, start_offset_s: float = 0.0):
        if not rate > 0:
            raise BagError(f"--rate must be > 0, got {rate}")
        want = [topics.CMD_VEL] + ([topics.GAIT_COMMAND] if with_gait_command else [])
        present = [t for t in want if t in bag.topics]
        if topics.CMD_VEL not in present:
            raise BagError(f"bag {bag.path} has no {topics.CMD_VEL} to re-drive")
        if with_gait_command and topics.GAIT_COMMAND not in present:
            raise BagError(f"bag {bag.path} has no {topics.GAIT_COMMAND} (drop --with-gait-command)")
        msgs = [(t, ts, d) for t, _, ts, d in bag.messages(present)]
        ref = None if bag.custom_data.get(STAMP_KEY) == "sim" else sim_time_reference(bag)
        ts = np.array([m[1] for m in msgs], np.int64)
        if bag.custom_data.get(STAMP_KEY) == "sim":
            sim, origin = ts / NS, bag.start_ns / NS
            self.time_base = "sim"
        elif ref is not None:
            sim, origin = map_to_sim(ts, ref), float(np.min(ref[1]))
            self.time_base = "sim"
        else:
            sim, origin = ts / NS, bag.start_ns / NS
            self.time_base = "receive"
        origin += start_offset_s
        late = [(float((s - origin) / rate), t, d) for s, (t, _, d) in zip(sim, msgs) if s >= origin]
        early: dict[str, bytes] = {}
        for s, (t, _, d) in zip(sim, msgs):
            if s < origin:
                early[t] = d
        self.queue = [(0.0, t, d) for t, d in early.items()] + late
        self.queue.sort(key=lambda x: x[0])
        self.types = {t: bag.topics[t].msgtype for t in present}
        self._i = 0

    #: pop_due takes the live sim time elapsed since the live stack's first /clock
    absolute = False

    def pop_due(self, elapsed_s: float) -> list[tuple[str, bytes]]:
        out = []
        while self._i < len(self.queue) and self.queue[self._i][0] <= elapsed_s + 1e-9:
            out.append(self.queue[self._i][1:])
            self._i += 1
        return out

    @property
    def done(self) -> bool:
        return self._i >= len(self.queue)

    @property
    def next_due(self) -> float | None:
        return self.queue[self._i][0] if not self.done else None


class ExactRedriveSchedule(RedriveSchedule):
    """Exact re-drive of a lock-step run recorded from t = 0 into a fresh lock-step stack.

    The bag's /cmd_vel_applied (the command each recorded policy tick used, stamped with
    the tick) goes out on /cmd_vel_stamped ``lead_s`` of sim time ahead of the tick, and
    each /gait_command when the live clock reaches the selector slot it was received in
    (the policy node stamps a gait command on receipt, rounded to that slot grid). With
    the same sim seed and no live selector, the live joint states equal the recorded ones.
    ``pop_due`` takes the live absolute sim time (s).
    """

    absolute = True

    def __init__(self, bag: Bag, selector_period: float = 0.2, lead_s: float = 0.5):
        need = [topics.CMD_VEL_APPLIED, topics.GAIT_COMMAND]
        missing = [t for t in need if t not in bag.topics or not bag.topics[t].count]
        if missing:
            raise BagError(f"bag {bag.path} has no {' or '.join(missing)}: an exact re-drive needs what the "
                           "policy applied (record every topic of the stack)")
        applied = [(cdr_stamp_ns(d) / NS, d) for _, _, _, d in bag.messages([topics.CMD_VEL_APPLIED])]
        first = min(t for t, _ in applied)
        if first > 1e-6:
            raise BagError(f"bag {bag.path} starts at t={first:.3f} s: an exact re-drive needs the run from "
                           "t=0 (record it with the sim's lockstep_wait_subscribers)")
        gait = [(ts, d) for _, _, ts, d in bag.messages([topics.GAIT_COMMAND])]
        gts = np.array([g[0] for g in gait], np.int64)
        if bag.custom_data.get(STAMP_KEY) == "sim":
            gsim = gts / NS
        else:
            ref = sim_time_reference(bag)
            if ref is None:
                raise BagError(f"bag {bag.path} has neither {topics.CLOCK} nor {topics.JOINT_STATES} "
                               f"to place {topics.GAIT_COMMAND} in sim time")
            gsim = map_to_sim(gts, ref)
        slots = np.round(gsim / selector_period) * selector_period
        if not len(slots) or slots.min() > 1e-6:
            # a lock-step policy's first tick waits for a /gait_command of slot 0 (nodes/policy.py)
            raise BagError(f"bag {bag.path} has no {topics.GAIT_COMMAND} at t=0: an exact re-drive needs "
                           "the run from t=0 with its selector")
        self.queue = [(max(t - lead_s, 0.0), topics.CMD_VEL_STAMPED, d) for t, d in applied]
        self.queue += [(float(s), topics.GAIT_COMMAND, d) for s, (_, d) in zip(slots, gait)]
        self.queue.sort(key=lambda x: x[0])
        self.types = {topics.CMD_VEL_STAMPED: bag.topics[topics.CMD_VEL_APPLIED].msgtype,
                      topics.GAIT_COMMAND: bag.topics[topics.GAIT_COMMAND].msgtype}
        self.time_base = "sim"
        self.end_s = max(t for t, _ in applied)
        self._i = 0
