"""The stack started by a Python process of another venv with the ROS 2 wheels (issue 28): its
processes get this venv's environment, and the recorder records /tf (core.process_env)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from multigait_control.bags.reader import Bag
from multigait_control.core import process_env as pe
from multigait_control.core.paths import REPO
from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig
from multigait_control.stack.demo import start_recorder, stop_recorder
from multigait_control.testing.untrained import write_policy_dir
from multigait_msgs_py import topics
from ros_probe import Probe

pytestmark = pytest.mark.ros

#: What a process needs tf2_msgs's type support for: a /tf publisher.
TF_PUBLISHER = ("import rclpy; from tf2_msgs.msg import TFMessage; rclpy.init(); "
                "rclpy.create_node('tf_check').create_publisher(TFMessage, '/tf', 1); print('tf ok')")


def foreign_lib(tmp: Path) -> str:
    """A library folder like another venv's with the same wheels: links to this venv's lib/ and
    ros_*.libs files, without tf2_msgs, which only this venv's set-up built."""
    out = tmp / "other_venv_lib"
    out.mkdir()
    for d in pe.library_dirs():
        for f in Path(d).iterdir():
            if f.name.endswith(".so") or ".so." in f.name:
                if not f.name.startswith("libtf2_msgs") and not (out / f.name).exists():
                    (out / f.name).symlink_to(f)
    return str(out)


@pytest.fixture
def foreign_parent(tmp_path, monkeypatch):
    """This process's environment as a child of another venv's Python: the bootstrap mark
    inherited and LD_LIBRARY_PATH at the other venv's libraries only."""
    lib = foreign_lib(tmp_path)
    monkeypatch.setenv(pe.BOOTSTRAP_MARK, "1")
    monkeypatch.setenv("LD_LIBRARY_PATH", lib)
    return lib


def test_the_foreign_environment_lacks_tf2_msgs(foreign_parent):
    # the fault itself, so that the test below tests something: a child given this environment
    p = subprocess.run([sys.executable, "-c", TF_PUBLISHER], capture_output=True, text=True, timeout=60)
    assert p.returncode != 0 and "libtf2_msgs__rosidl_typesupport" in p.stderr, p.stderr[-2000:]


def test_stack_and_recorder_started_from_another_venv_record_tf(foreign_parent, tmp_path):
    cfg = StackConfig(mode="lockstep", selector="fixed", gait="trot", frequency=2.0,
                      policy_dir=str(write_policy_dir(tmp_path / "pol")), wait_subscribers=3)  # + recorder, probe
    stack = Stack(cfg, log_dir=str(tmp_path / "logs"), quiet=True)
    stack.env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    bag = str(tmp_path / "bag")
    recorder = start_recorder(bag, stack.env, tmp_path / "logs")
    probe = Probe("child_env_probe")
    try:
        assert recorder.poll() is None, (tmp_path / "logs" / "record.log").read_text()[-2000:]
        with stack:
            probe.wait_for(lambda: probe.latest_stamp() >= 1.0 or stack.dead(), 120, "1 s of sim time")
            assert not stack.dead(), (stack.dead(), (tmp_path / "logs" / "sim.log").read_text()[-2000:])
    finally:
        probe.close()
        stop_recorder(recorder, bag, who="test")
    assert recorder.returncode == 0, (tmp_path / "logs" / "record.log").read_text()[-2000:]
    with Bag(bag) as b:
        assert b.topics[topics.TF].count >= 40, b.topics.get(topics.TF)  # 50 Hz of sim time, >= 1 s


@pytest.mark.parametrize("entry", ["multigait_control.stack.bringup", "multigait_control.stack.demo",
                                   "multigait_control.stack.soak", "scripts"])
def test_an_entry_point_started_from_another_venv_runs_in_this_ones(foreign_parent, entry):
    # bring-up, the demo and the soak re-execute themselves at main(); the scripts export the environment
    if entry == "scripts":
        cmd = ["bash", "-c", f'source scripts/project_env.sh && .venv/bin/python -c "{TF_PUBLISHER}"']
    else:
        code = f"import sys\nfrom {entry} import main\nsys.argv = ['x', '--help']\ntry:\n    main()\n" \
               f"except SystemExit:\n    pass\n{TF_PUBLISHER}"
        cmd = [sys.executable, "-c", code]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "tf ok" in p.stdout, p.stderr[-2000:]
