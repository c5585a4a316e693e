from glob import glob

from setuptools import find_packages, setup

package_name = "multigait_msgs_py"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools", "numpy"],
    zip_safe=True,
    maintainer="multigait developers",
    maintainer_email="multigait@example.org",
    description="Pure-Python message layer of multigait: gait table, labelled-array codecs, topics, QoS.",
    license="Apache-2.0",
)
