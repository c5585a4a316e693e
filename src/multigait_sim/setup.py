import os
from glob import glob

from setuptools import find_packages, setup

package_name = "multigait_sim"
here = os.path.dirname(os.path.abspath(__file__))
models = sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, "..", "..", "models", "*.xml")))

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/models", models),
    ],
    install_requires=["setuptools", "numpy", "mujoco"],
    zip_safe=True,
    maintainer="multigait developers",
    maintainer_email="multigait@example.org",
    description="MuJoCo simulation of the A1 for multigait: 1 kHz PD, terrains, randomisation, the sim node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = multigait_sim.sim:main",
        ],
    },
)
