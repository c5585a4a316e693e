"""Policy files: TorchScript gait policies with their metadata (format, check, load), shared with export.

A policy artifact is a TorchScript module saved with ``metadata.json`` in its extra
files (see multigait_control.training.export). ``load_policy`` refuses a file whose
joint order, observation layout or scales, action scale or control rate differ from
what the runner builds, and says what differs.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

from multigait_control.core.observation import ObservationConfig
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.dynamics import JointDynamics
from multigait_sim.pd import PDConfig

FORMAT = "multigait-policy/1"
#: Joint dynamics of the A1 model that policies exported before ``joint_dynamics`` entered
#: their metadata were trained on (models/a1.xml before the energy issue).
LEGACY_JOINT_DYNAMICS = JointDynamics(damping=1.0, frictionloss=0.2, armature=0.01)


class PolicyIncompatible(ValueError):
    """A policy file that this runner cannot run (missing, unreadable or mismatched metadata)."""


@dataclass(frozen=True)
class PolicyConfig:
    """Policy runner settings.

    Attributes:
        control_dt: policy period (s), 50 Hz.
        obs: observation layout and scales the policies must have been trained with.
        pd: PD gains and action scale the policies must have been trained with.
        gait_delay: a /gait_command stamped t applies from the first tick at or after t + gait_delay (s).
        start_ramp_s: after a (re)start the joint targets blend from the joint positions of
            the first tick (where the robot stands: the nominal pose, or the sim's crouched
            safe stance) to the policy's over this time (s), so a policy taking over (a fresh
            history, a fresh phase) cannot jump the joints (its first action may be large).
        switch_blend_s: when the gait weights change, the runner cross-fades from the
            weights in use to the new ones over this time (s), linearly per tick, on the new
            command's phase (eq. 5's blend; measured by evaluation.handoff); 0 switches at
            once, as the paper's selector and FSM do. Default 0.3: handed a trotting robot at
            once the committed walk fell in 2 of 22 handoffs over a trot stride (the knee-free
            walks before it 5-7), with the cross-fade in none (results/handoff_trot_walk*).
        stand_command: a command whose |v_x|, |v_y| (m/s) and |omega_z| (rad/s) are all at most
            this is "stand still".
        stand_after_s: once the command has been "stand still" this long (s), the runner
            cross-fades the policy's joint targets into the nominal stance
            (robot.DEFAULT_JOINT_POS) over ``stand_blend_s``, the policy running on (balancing)
            through the fade; then it stands, the policy idle and the gait phase frozen. The
            first command above ``stand_command`` restarts the policy on a fresh observation
            history from the stance, through the start ramp, with the phase resumed where it
            stopped (during the fade, the fade reverses instead). The gait policies drift at a
            zero command (the 0.8 Hz walk at 0.09-0.13 m/s), so standing is the stack's job.
            0 turns it off (the policy runs at every command).
        stand_blend_s: time (s) of the cross-fade into the stance. Blending the targets alone,
            with the policy stopped, tipped the walk over at some phases of its stride.
    """

    control_dt: float = 0.02
    obs: ObservationConfig = field(default_factory=ObservationConfig)
    pd: PDConfig = field(default_factory=PDConfig)
    gait_delay: float = 0.02
    start_ramp_s: float = 0.5
    switch_blend_s: float = 0.3
    stand_command: float = 0.02
    stand_after_s: float = 0.3
    stand_blend_s: float = 0.5

    def expected_metadata(self) -> dict:
        return {
            "joint_names": list(robot.JOINT_NAMES),
            "observation": self.obs.to_metadata(),
            "action_scale": self.pd.action_scale,
            "control_dt": self.control_dt,
            "default_joint_pos": [round(float(x), 6) for x in robot.DEFAULT_JOINT_POS],
        }


@dataclass
class LoadedPolicy:
    gait: str
    module: object  # torch.jit.ScriptModule
    metadata: dict
    path: Path

    @property
    def frequency_input(self) -> bool:
        """Whether its observation carries the gait frequency after the last action."""
        return trained_frequency_input(self.metadata)


def read_metadata(path: Path) -> tuple[object, dict]:
    import torch

    if not path.exists():
        raise PolicyIncompatible(f"policy file {path} does not exist")
    extra = {"metadata.json": ""}
    try:
        module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
    except Exception as exc:  # noqa: BLE001 - any load failure is a bad file
        raise PolicyIncompatible(f"{path} is not a TorchScript policy: {exc}") from None
    if not extra["metadata.json"]:
        raise PolicyIncompatible(f"{path} carries no metadata.json: export it with multigait_control.training.export")
    try:
        meta = json.loads(extra["metadata.json"])
    except json.JSONDecodeError as exc:
        raise PolicyIncompatible(f"{path}: metadata.json is not valid JSON ({exc})") from None
    return module, meta


def trained_frequency_input(meta: dict) -> bool:
    """Whether the policy's observation carries the gait frequency (core.observation's
    ``frequency_input``; False for files exported before it existed)."""
    obs = meta.get("observation")
    return isinstance(obs, dict) and obs.get("frequency_input") is True


def check_metadata(meta: dict, config: PolicyConfig, path: Path | str = "policy") -> None:
    """Raise PolicyIncompatible naming every field that differs from what the runner builds.
    The gait frequency input may differ: the runner gives it to the policies that have it."""
    if meta.get("format") != FORMAT:
        raise PolicyIncompatible(f"{path}: metadata format {meta.get('format')!r}, expected {FORMAT!r}")
    diffs = []
    config = replace(config, obs=replace(config.obs, frequency_input=trained_frequency_input(meta)))
    for key, want in config.expected_metadata().items():
        got = meta.get(key)
        if isinstance(want, float) and isinstance(got, (int, float)):
            same = abs(got - want) < 1e-9
        else:
            same = json.loads(json.dumps(got)) == json.loads(json.dumps(want))
        if not same:
            diffs.append(f"{key}: file has {got!r}, runner expects {want!r}")
    if diffs:
        raise PolicyIncompatible(f"{path} is incompatible: " + "; ".join(diffs))


def trained_joint_dynamics(meta: dict) -> JointDynamics:
    """The passive joint dynamics a policy was trained on, from its metadata, so that an
    evaluation runs it on the robot it learned (LEGACY_JOINT_DYNAMICS for older files)."""
    jd = meta.get("joint_dynamics")
    return JointDynamics(**jd) if jd else LEGACY_JOINT_DYNAMICS


def trained_target_margin(meta: dict) -> float:
    """How far (rad) beyond the joint range the policy's PD targets were allowed to lie in
    training (multigait_sim.pd.PDConfig.target_margin; 0, clipped at the limits, for files
    exported before the margin entered their metadata)."""
    return float(meta.get("pd", {}).get("target_margin", 0.0))


def load_policy(path: Path | str, config: PolicyConfig = PolicyConfig(), gait: str | None = None) -> LoadedPolicy:
    path = Path(path)
    module, meta = read_metadata(path)
    check_metadata(meta, config, path)
    if gait is not None and meta.get("gait") != gait:
        raise PolicyIncompatible(f"{path} is a {meta.get('gait')!r} policy, expected {gait!r}")
    module.eval()
    return LoadedPolicy(meta["gait"], module, meta, path)


def load_policy_dir(policy_dir: Path | str, config: PolicyConfig = PolicyConfig(),
                    gaits: tuple[str, ...] = GAIT_NAMES) -> dict[str, LoadedPolicy]:
    """Load <policy_dir>/<gait>.pt for each gait; PolicyIncompatible lists the missing ones."""
    policy_dir = Path(policy_dir)
    missing = [g for g in gaits if not (policy_dir / f"{g}.pt").exists()]
    if missing:
        raise PolicyIncompatible(
            f"missing trained policies in {policy_dir}: {', '.join(g + '.pt' for g in missing)} "
            "(point the node at a folder that has them with --ros-args -p policy_dir:=<repo>/policies, "
            "or train them: python -m multigait_control.training.train <gait> --export)"
        )
    return {g: load_policy(policy_dir / f"{g}.pt", config, gait=g) for g in gaits}


