"""What the stack starts: StackConfig, the one source of bring-up's flags and the launch arguments.

Each field carries its help text, choices and whether it is a launch argument, so
``bringup``'s argparse (``add_arguments``/``from_args``) and ``launch/multigait.launch.py``
(``launch_arguments``) are generated from it and their defaults cannot drift.
"""

from __future__ import annotations

import argparse
from dataclasses import MISSING, dataclass, field, fields

from multigait_control.core.commands import CommandLimits
from multigait_control.core.policy_file import PolicyConfig
from multigait_msgs_py.gait_table import GAIT_NAMES


def _f(default, help: str, choices: tuple | None = None, launch: bool = False, cli: bool = True):
    meta = {"help": help, "choices": choices, "launch": launch, "cli": cli}
    if isinstance(default, dict):
        return field(default_factory=dict, metadata=meta)
    return field(default=default, metadata=meta)


#: Foxglove's default WebSocket port.
FOXGLOVE_PORT = 8765


@dataclass
class StackConfig:
    """What to start (every field is a ``bringup --flag``; those marked launch are also launch arguments).

    Attributes:
        mode: sim mode, realtime (paced to the wall clock) or lockstep (deterministic).
        selector: selector mode: auto (the learned selector where policies/selector.pt was
            trained over the installed gait policies, else the FSM with a warning), learned, fsm
            or fixed; none starts no selector (the gait commands come from elsewhere, e.g.
            ``replay --redrive --exact``).
        gait, frequency: for the fixed selector (Hz; <= 0: Table 4 nominal).
        terrain, seed: sim terrain and seed.
        init_noise: rad; the sim starts each joint within this of the nominal pose, drawn from the seed.
        joint_state_rate: /joint_states rate (Hz).
        policy_dir: folder of walk.pt, trot.pt, gallop.pt ('' = the repo's policies/).
        gaits: the policies the policy node loads (comma list).
        cmd_accel: the policy's and the selector's forward-command slew (m/s^2; 0: raw steps;
            core.commands.CommandLimits.accel).
        switch_blend_s: the policy's cross-fade of the gait weights on a switch (s;
            core.policy_file.PolicyConfig.switch_blend_s, default 0.3; 0: switch at once, as the paper).
        profile: command profile name or YAML path ('' = none).
        domain: ROS_DOMAIN_ID for every process (None: the inherited ROS_DOMAIN_ID, else one this
            process reserves for its life, core.ros_domain).
        wait_subscribers: lock-step only: the sim holds t = 0 until /joint_states has this
            many subscriptions (the policy node counts one; add a recorder, a probe). With
            listeners beside the policy, the policy also holds its first tick until
            /cmd_vel_applied has them, the selector until /gait_command has them and the
            policy, and a profile until /cmd_vel_stamped has them, the policy and the
            selector: every listener counted must take those streams, and records each
            from t = 0.
        exact_redrive: lock-step with no selector, driven by ``replay --redrive --exact``: the
            policy expects /cmd_vel_stamped from t = 0 and waits for each tick's command, as
            under a profile (without it a first tick can run before the re-driven stream has
            arrived, on a zero command, and the run differs from the recorded one).
        extra_sim_params: more sim parameters, name -> value (programmatic only).
        foxglove: TCP port of the Foxglove bridge (nodes/foxglove.py) to start beside the
            stack; 0 starts none (``--foxglove [PORT]``, 8765 when no port is given).
        loop_nice: nice value (-20 to 19; lower runs first) given to the sim, policy and
            selector processes and to their scheduling groups (``/proc/<pid>/autogroup``):
            each process starts in a session of its own, and where the kernel groups tasks
            by session (``sched_autogroup_enabled``) a task's nice counts only inside its
            group, so without this a ``nice 19`` training in another session takes as much
            CPU as the 1 kHz sim. Real-time mode only (a lock-step sim has no deadline, and a
            higher priority would let it outrun its listeners). Below 0 needs CAP_SYS_NICE
            (root); without it bring-up warns once and runs at the default priority. 0
            leaves them as started.
    """

    mode: str = _f("realtime", "sim mode", ("realtime", "lockstep"), launch=True)
    selector: str = _f("auto", "selector mode (auto: learned where selector.pt matches the gait policies, else fsm; "
                       "none: no selector, gait commands from a re-drive)",
                       ("auto", "fsm", "fixed", "learned", "none"), launch=True)
    gait: str = _f("trot", "gait of the fixed selector", GAIT_NAMES, launch=True)
    frequency: float = _f(0.0, "gait frequency of the fixed selector (Hz; <= 0: the Table 4 nominal)", launch=True)
    terrain: str = _f("flat", "sim terrain (flat, fractal, slope, gaps, discrete, course)", launch=True)
    seed: int = _f(0, "sim seed", launch=True)
    init_noise: float = _f(0.0, "rad: the robot starts each joint within this of the nominal pose, drawn from the "
                           "seed (0: the nominal pose; the demo: 0.1)", launch=True)
    joint_state_rate: float = _f(200.0, "/joint_states rate (Hz; divides 1000)", launch=True)
    policy_dir: str = _f("", "folder of walk.pt, trot.pt, gallop.pt (default: the repo's policies/)", launch=True)
    gaits: str = _f("walk,trot,gallop", "policies the policy node loads (comma list)")
    cmd_accel: float = _f(CommandLimits.accel, "forward command slew of the policy and the selector "
                          "(m/s^2, CommandSlew; 0: raw steps)", launch=True)
    switch_blend_s: float = _f(PolicyConfig.switch_blend_s, "the policy's cross-fade of the gait weights on a "
                               "switch (s; 0: at once)", launch=True)
    profile: str = _f("", "command profile (name in config/profiles or YAML path)")
    domain: int | None = _f(None, "ROS_DOMAIN_ID (default: the inherited one, else a private one reserved)")
    wait_subscribers: int = _f(0, "lock-step: hold t=0 until /joint_states has N subscriptions (policy + recorder: 2)")
    exact_redrive: bool = _f(False, "lock-step, no selector: the policy waits for each tick's re-driven "
                             "/cmd_vel_stamped from t=0 (for replay --redrive --exact)")
    extra_sim_params: dict = _f({}, "", cli=False)
    foxglove: int = _f(0, "", cli=False)
    loop_nice: int = _f(-10, "real time: nice of the sim, policy and selector and of their scheduling groups "
                        "(lower runs first under load; below 0 needs CAP_SYS_NICE; 0: leave them)")

    def __post_init__(self) -> None:
        if not -20 <= int(self.loop_nice) <= 19:
            raise ValueError(f"loop_nice must be a nice value in -20..19, got {self.loop_nice}")
        if self.exact_redrive and (self.mode != "lockstep" or self.selector != "none"):
            raise ValueError("exact_redrive needs mode lockstep and selector none (the re-drive brings the gait "
                             f"commands), got mode {self.mode!r}, selector {self.selector!r}")

    @staticmethod
    def add_foxglove_argument(parser: argparse.ArgumentParser) -> None:
        """``--foxglove [PORT]``: also start the live Foxglove view (bring-up and the demo)."""
        parser.add_argument("--foxglove", nargs="?", type=int, const=FOXGLOVE_PORT, default=0, metavar="PORT",
                            help=f"also serve a live Foxglove view on ws://127.0.0.1:PORT (default {FOXGLOVE_PORT})")

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        """One ``--flag`` per field (underscores as dashes), with the field's default and help."""
        for f in fields(cls):
            m = f.metadata
            if not m.get("cli", True):
                continue
            default = None if f.default is MISSING else f.default
            if isinstance(default, bool):
                parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, default=default,
                                    action=argparse.BooleanOptionalAction, help=m["help"])
                continue
            kind = {"float": float, "int": int, "str": str}.get(str(f.type).split(" ")[0])
            parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, default=default,
                                type=kind or int, choices=m.get("choices"),
                                help=f"{m['help']} (default: {default!r})")

    @classmethod
    def from_args(cls, ns: argparse.Namespace) -> StackConfig:
        kw = {f.name: getattr(ns, f.name) for f in fields(cls) if f.metadata.get("cli", True)}
        return cls(**kw, foxglove=getattr(ns, "foxglove", 0) or 0)

    @classmethod
    def launch_arguments(cls) -> dict[str, str]:
        """Launch argument name -> default (as launch wants it, a string)."""
        return {f.name: str(f.default) for f in fields(cls) if f.metadata.get("launch")}
