"""How late a real-time simulator gets its controller's commands (ROS-free).

A policy node answers each control-boundary state with a /joint_command stamped with that
state's time. In real time the sim keeps stepping while the policy computes, so a command
takes effect ``delay`` after the state it answers: the message latency on a quiet machine,
one or more control periods when the machine is loaded. The policies were trained with an
action latency of 0 to 20 ms (Table 2, one control period), so a longer delay, or a control
period that ends with no new command at all, is outside what they saw.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class TimingWindow:
    """Figures of one window of control periods.

    Attributes:
        periods: control periods that ended in the window.
        missed: of them, periods in which no new command was applied.
        commands: commands applied in the window.
        late: of them, commands applied more than one control period after their stamp.
        delay_max_s: the largest delay (s, sim time) from a command's stamp to the step that
            applied it; 0 when no command came.
        delay_sum_s: the sum of the delays (s), for the mean.
        paused_s: wall time (s) the sim held its physics for a late command
            (``max_command_delay_ms``).
    """

    periods: int = 0
    missed: int = 0
    commands: int = 0
    late: int = 0
    delay_max_s: float = 0.0
    delay_sum_s: float = 0.0
    paused_s: float = 0.0

    @property
    def delay_mean_s(self) -> float:
        return self.delay_sum_s / self.commands if self.commands else 0.0


class CommandTiming:
    """Counts, on sim time, how late commands are applied and which control periods get none.

    ``on_command(sim_t, stamp)`` when the sim applies a command (both in s of sim time);
    ``on_boundary()`` at the end of every control period (periods before the first command,
    while no controller has started, are not counted); ``take()`` returns the window since
    the last ``take`` and starts a new one; ``total`` accumulates every window.
    """

    def __init__(self, control_period: float):
        if not control_period > 0:
            raise ValueError(f"control period must be > 0 s, got {control_period}")
        self.control_period = float(control_period)
        self.total = TimingWindow()
        self._window = TimingWindow()
        self._got = False
        self._started = False

    def on_command(self, sim_t: float, stamp: float) -> None:
        # A stamp ahead of the sim (a command for a restarted sim's old timeline) counts as 0 s.
        delay = max(float(sim_t) - float(stamp), 0.0)
        late = delay > self.control_period + 1e-9
        for w in (self._window, self.total):
            w.commands += 1
            w.late += int(late)
            w.delay_sum_s += delay
            w.delay_max_s = max(w.delay_max_s, delay)
        self._got = self._started = True

    def on_boundary(self) -> None:
        if not self._started:
            return
        for w in (self._window, self.total):
            w.periods += 1
            w.missed += int(not self._got)
        self._got = False

    def on_pause(self, wall_s: float) -> None:
        for w in (self._window, self.total):
            w.paused_s += float(wall_s)

    def take(self) -> TimingWindow:
        w, self._window = self._window, TimingWindow()
        return w

