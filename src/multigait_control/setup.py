import os
from glob import glob

from setuptools import find_packages, setup

package_name = "multigait_control"
here = os.path.dirname(os.path.abspath(__file__))
# The trained policies (and their records) live at the repo root; a colcon install carries them.
policies = sorted(os.path.relpath(p, here) for pat in ("*.pt", "*_record.json")
                  for p in glob(os.path.join(here, "..", "..", "policies", pat)))

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.py")),
        ("share/" + package_name + "/config/profiles", glob("config/profiles/*.yaml")),
        ("share/" + package_name + "/config/foxglove", glob("config/foxglove/*.json")),
        ("share/" + package_name + "/config/rviz", glob("config/rviz/*.rviz")),
        ("share/" + package_name + "/policies", policies),
    ],
    install_requires=["setuptools", "numpy", "torch", "pyyaml"],
    zip_safe=True,
    maintainer="multigait developers",
    maintainer_email="multigait@example.org",
    description="multigait control: phase generator, observation builder, gait policies, selectors, nodes, training.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "policy = multigait_control.nodes.policy:main",
            "selector = multigait_control.nodes.selector:main",
            "teleop = multigait_control.nodes.teleop:main",
            "profile = multigait_control.nodes.profile:main",
            "foxglove = multigait_control.nodes.foxglove:main",
            "mpc = multigait_control.nodes.mpc:main",
            "bringup = multigait_control.stack.bringup:main",
            "demo = multigait_control.stack.demo:main",
            "soak = multigait_control.stack.soak:main",
            "train = multigait_control.training.train:main",
            "benchmark = multigait_control.stack.runtime_benchmark:main",
            "record = multigait_control.bags.record:main",
            "replay = multigait_control.bags.replay:main",
            "analyze = multigait_control.bags.analyze:main",
            "view = multigait_control.bags.view:main",
        ],
    },
)
