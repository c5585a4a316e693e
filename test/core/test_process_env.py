"""core.process_env: a child's environment is this venv's whatever the parent's was."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from multigait_control.core import process_env as pe
from multigait_control.core.paths import REPO

FOREIGN = {"PATH": os.environ["PATH"], pe.BOOTSTRAP_MARK: "1", "LD_LIBRARY_PATH": "/other/venv/lib:/opt/cuda/lib"}


def test_this_venv_has_the_wheels_libraries_and_tf2_msgs():
    own = pe.library_dirs()
    assert own[0] == os.path.join(sys.prefix, "lib")
    assert any(d.endswith("ros_rcl.libs") for d in own)
    assert os.path.exists(os.path.join(own[0], "libtf2_msgs__rosidl_typesupport_fastrtps_c.so"))


def test_a_foreign_parent_environment_gets_this_venvs_libraries_first():
    own = pe.library_dirs()
    assert not pe.in_project_env(FOREIGN)
    env = pe.project_env(FOREIGN)
    parts = env["LD_LIBRARY_PATH"].split(os.pathsep)
    assert parts == [*own, "/other/venv/lib", "/opt/cuda/lib"]  # the caller's own folders kept, after ours
    assert env[pe.BOOTSTRAP_MARK] == "1" and pe.in_project_env(env)
    assert pe.project_env(env) == env  # idempotent: a grandchild gets the same
    assert FOREIGN["LD_LIBRARY_PATH"] == "/other/venv/lib:/opt/cuda/lib"  # the base is not changed


def test_the_wheels_bootstrap_order_counts_as_the_project_environment():
    # the wheels' bootstrap adds its folders as a set: any order of them is right
    own = pe.library_dirs()
    env = {pe.BOOTSTRAP_MARK: "1", "LD_LIBRARY_PATH": os.pathsep.join(reversed(own))}
    assert pe.in_project_env(env)
    assert not pe.in_project_env({"LD_LIBRARY_PATH": os.pathsep.join(own)})  # no mark: would re-execute


def test_without_the_wheels_bootstrap_the_environment_is_left_alone(tmp_path):
    # a ROS 2 distribution's Python: its setup script owns the library path
    assert pe.library_dirs(str(tmp_path)) == []
    assert pe.project_env(FOREIGN, prefix=str(tmp_path)) == FOREIGN
    assert pe.in_project_env(FOREIGN, prefix=str(tmp_path))


@pytest.mark.parametrize("mark", ["1", None])
def test_the_scripts_export_the_project_environment(mark):
    env = dict(FOREIGN)
    if mark is None:
        del env[pe.BOOTSTRAP_MARK]  # the venv's own bootstrap runs first; the order is then ours
    out = subprocess.run(["bash", "-c", 'source scripts/project_env.sh && echo "$LD_LIBRARY_PATH|$' +
                          pe.BOOTSTRAP_MARK + '"'], cwd=REPO, env=env, capture_output=True, text=True,
                         timeout=60, check=True).stdout.strip()
    path, got_mark = out.split("|")
    assert path.split(os.pathsep)[:len(pe.library_dirs())] == pe.library_dirs() and got_mark == "1"
