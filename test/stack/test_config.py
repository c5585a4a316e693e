"""StackConfig is the one source of bring-up's flags and the launch arguments."""

import ast
from dataclasses import fields

import pytest
from conftest import REPO

from multigait_control.stack.bringup import parse_args
from multigait_control.stack.config import StackConfig


def test_bringup_flags_and_defaults_come_from_stackconfig():
    cfg = StackConfig.from_args(parse_args([]))
    assert cfg == StackConfig()
    assert cfg.mode == "realtime"
    cfg = StackConfig.from_args(parse_args(["--mode", "lockstep", "--joint-state-rate", "1000", "--domain", "42",
                                            "--gait", "walk", "--frequency", "0.8"]))
    got = (cfg.mode, cfg.joint_state_rate, cfg.domain, cfg.gait, cfg.frequency)
    assert got == ("lockstep", 1000.0, 42, "walk", 0.8)


def test_launch_arguments_are_stackconfig_fields_with_its_defaults():
    args = StackConfig.launch_arguments()
    by_name = {f.name: f for f in fields(StackConfig)}
    assert {"mode", "selector", "gait", "frequency", "terrain", "seed", "joint_state_rate", "policy_dir"} <= set(args)
    for name, default in args.items():
        assert default == str(by_name[name].default)
    # the launch file reads them from StackConfig rather than typing its own
    src = (REPO / "src/multigait_control/launch/multigait.launch.py").read_text()
    assert "StackConfig.launch_arguments()" in src
    ast.parse(src)


def test_foxglove_flag_starts_the_bridge_on_its_port():
    from multigait_control.stack.bringup import commands, parse_args

    assert "foxglove" not in commands(StackConfig.from_args(parse_args([])))
    cfg = StackConfig.from_args(parse_args(["--foxglove"]))
    assert cfg.foxglove == 8765
    cmd = commands(cfg)["foxglove"]
    assert "multigait_control.nodes.foxglove" in cmd and "port:=8765" in cmd
    assert StackConfig.from_args(parse_args(["--foxglove", "9001"])).foxglove == 9001


def test_exact_redrive_makes_the_policy_wait_for_the_stamped_stream_from_t0():
    from multigait_control.stack.bringup import commands

    assert "stamped_commands:=false" in commands(StackConfig(mode="lockstep", selector="none"))["policy"]
    cfg = StackConfig.from_args(parse_args(["--mode", "lockstep", "--selector", "none", "--exact-redrive"]))
    assert cfg.exact_redrive
    assert "stamped_commands:=true" in commands(cfg)["policy"]
    for bad in (["--exact-redrive"], ["--mode", "lockstep", "--selector", "fsm", "--exact-redrive"]):
        with pytest.raises(ValueError, match="exact_redrive needs mode lockstep and selector none"):
            StackConfig.from_args(parse_args(bad))
