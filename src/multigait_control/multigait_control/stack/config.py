"""What the stack starts: StackConfig, the one source of bring-up's flags and the launch arguments."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class StackConfig:
    """What to start.

    Attributes:
        mode: sim mode, realtime or lockstep.
        selector: selector mode, fsm, fixed or learned; none starts no selector (the
            gait commands come from elsewhere, e.g. ``replay --redrive --exact``).
        gait, frequency: for the fixed selector (Hz; <= 0: Table 4 nominal).
        terrain, seed: sim terrain and seed.
        joint_state_rate: /joint_states rate (Hz).
        policy_dir: folder of walk.pt, trot.pt, gallop.pt ('' = the repo's policies/).
        gaits: the policies the policy node loads (comma list).
        profile: command profile name or YAML path ('' = none).
        domain: ROS_DOMAIN_ID for every process (None: from this process's id).
        wait_subscribers: lock-step only: the sim holds t = 0 until /joint_states has this
            many subscriptions (the policy node counts one; add a recorder, a probe).
        extra_sim_params: more sim parameters, name -> value.
    """

    mode: str = "lockstep"
    selector: str = "fsm"
    gait: str = "trot"
    frequency: float = 0.0
    terrain: str = "flat"
    seed: int = 0
    joint_state_rate: float = 200.0
    policy_dir: str = ""
    gaits: str = "walk,trot,gallop"
    profile: str = ""
    domain: int | None = None
    wait_subscribers: int = 0
    extra_sim_params: dict = field(default_factory=dict)
