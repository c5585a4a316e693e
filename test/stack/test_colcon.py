"""The ROS 2 machine path: a colcon build of the three packages, run from its install space.

colcon (colcon-common-extensions, from PyPI) builds the ament_python packages into a
temporary workspace; the installed ``sim``, ``policy`` and ``selector`` executables start
from it with nothing but ``source install/setup.bash`` (no ros2 CLI), find the models and
the trained policies in the install's share folders, and publish.
"""

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO

from multigait_msgs_py import topics
from ros_probe import Probe

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = pytest.mark.ros
COLCON = Path(sys.executable).parent / "colcon"


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    if not COLCON.exists():
        pytest.skip("colcon is not installed in this environment")
    if not all((REPO / "policies" / f"{g}.pt").exists() for g in ("walk", "trot", "gallop")):
        pytest.skip("no trained policies to install")
    ws = tmp_path_factory.mktemp("ws")
    (ws / "src").mkdir()
    os.symlink(REPO, ws / "src" / "multigait")
    r = subprocess.run([str(COLCON), "build", "--base-paths", str(ws / "src" / "multigait" / "src"),
                        "--build-base", str(ws / "build"), "--install-base", str(ws / "install")],
                       cwd=ws, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    yield ws / "install"
    shutil.rmtree(ws, ignore_errors=True)


def _start(install, pkg, exe, *params):
    script = install / pkg / "lib" / pkg / exe
    assert script.exists(), script
    ros_args = " ".join(f"-p {p}" for p in params)
    cmd = f"source {install}/setup.bash && exec {script} --ros-args {ros_args}"
    return subprocess.Popen(["bash", "-c", cmd], cwd="/", stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)


def test_installed_packages_carry_models_and_policies(install):
    share = install / "multigait_control" / "share" / "multigait_control"
    assert all((share / "policies" / f"{g}.pt").exists() for g in ("walk", "trot", "gallop"))
    assert (install / "multigait_sim" / "share" / "multigait_sim" / "models" / "a1.xml").exists()
    assert (share / "config" / "profiles" / "ramp.yaml").exists()


def test_installed_executables_come_up_and_publish(install):
    probe = Probe("colcon_probe")
    procs = {}
    try:
        procs["sim"] = _start(install, "multigait_sim", "sim", "mode:=realtime")
        procs["policy"] = _start(install, "multigait_control", "policy", "use_sim_time:=true")
        procs["selector"] = _start(install, "multigait_control", "selector", "use_sim_time:=true")
        for topic in (topics.JOINT_STATES, topics.GAIT_COMMAND, topics.JOINT_COMMAND):
            probe.wait_for(lambda t=topic: len(probe.get(t)) > 5, 90, f"{topic} from the installed stack")
    finally:
        out = {}
        for name, p in procs.items():
            os.killpg(p.pid, signal.SIGINT)
            try:
                out[name] = p.communicate(timeout=15)[0]
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                out[name] = p.communicate()[0]
        probe.close()
    # the policy node loaded the policies the install carries, not the checkout's
    assert str(install / "multigait_control" / "share" / "multigait_control" / "policies") in out["policy"], out
