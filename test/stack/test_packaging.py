"""Packaging: ament_python packages that colcon and ros2 run can use; the launch file."""

import ast
import configparser
import importlib
import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("multigait_msgs_py", "multigait_sim", "multigait_control")


@pytest.mark.parametrize("pkg", PACKAGES)
def test_ament_python_package(pkg):
    root = REPO / "src" / pkg
    xml = ET.parse(root / "package.xml").getroot()
    assert xml.get("format") == "3"
    assert xml.findtext("name") == pkg
    assert xml.find("export/build_type").text == "ament_python"
    assert (root / "resource" / pkg).exists()
    cfg = configparser.ConfigParser()
    cfg.read(root / "setup.cfg")
    assert cfg["install"]["install_scripts"] == f"$base/lib/{pkg}"
    deps = {d.text for d in xml.findall("exec_depend")}
    assert "rclpy" in deps


def console_scripts(pkg):
    tree = ast.parse((REPO / "src" / pkg / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values, strict=True):
                if isinstance(k, ast.Constant) and k.value == "console_scripts":
                    return [ast.literal_eval(e) for e in v.elts]
    return []


@pytest.mark.parametrize("pkg", ("multigait_sim", "multigait_control"))
def test_console_scripts_resolve(pkg):
    scripts = console_scripts(pkg)
    assert scripts
    for entry in scripts:
        name, target = (s.strip() for s in entry.split("="))
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), entry


def test_design_executables_exist():
    names = {e.split("=")[0].strip() for e in console_scripts("multigait_control")}
    assert {"policy", "selector"} <= names
    assert [e.split("=")[0].strip() for e in console_scripts("multigait_sim")] == ["sim"]


@pytest.mark.skipif(importlib.util.find_spec("launch") is None or importlib.util.find_spec("launch_ros") is None,
                    reason="ROS 2 launch is not installed (PyPI has no launch/launch_ros)")
def test_launch_file_builds():
    spec = importlib.util.spec_from_file_location("ml", REPO / "src/multigait_control/launch/multigait.launch.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert len(mod.generate_launch_description().entities) > 3
