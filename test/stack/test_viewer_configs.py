"""The RViz2 config and the launch file's viewer arguments point at what the stack publishes."""

import yaml
from conftest import REPO

from multigait_msgs_py import topics

PKG = REPO / "src" / "multigait_control"


def test_rviz_config_shows_the_robot_from_the_description_and_tf_in_odom():
    cfg = yaml.safe_load((PKG / "config/rviz/multigait.rviz").read_text())
    vm = cfg["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "odom"
    displays = {d["Class"]: d for d in vm["Displays"]}
    model = displays["rviz_default_plugins/RobotModel"]
    assert model["Description Source"] == "Topic"
    assert model["Description Topic"]["Value"] == topics.ROBOT_DESCRIPTION
    assert model["Description Topic"]["Durability Policy"] == "Transient Local"  # latched, as the sim sends it
    assert "rviz_default_plugins/TF" in displays
    assert vm["Views"]["Current"]["Target Frame"] == "base_link"


def test_launch_file_has_rviz_and_foxglove_arguments_and_the_package_installs_the_configs():
    launch = (PKG / "launch/multigait.launch.py").read_text()
    assert '"rviz"' in launch and '"multigait.rviz"' in launch and 'executable="foxglove"' in launch
    setup = (PKG / "setup.py").read_text()
    assert "config/rviz/*.rviz" in setup and "config/foxglove/*.json" in setup
    assert "foxglove = multigait_control.nodes.foxglove:main" in setup
