"""ament_python package lfjax_ros2 (colcon build): the leader and follower nodes, the launch file."""

from glob import glob

from setuptools import setup

PACKAGE = "lfjax_ros2"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],  # numpy comes from python3-numpy; lfjax_runtime from pip (runtime/README.md)
    # Without ROS 2: `pip install ./runtime "./runtime/ros2[dds]"` runs the nodes on Cyclone DDS (lfjax_ros2.dds);
    # `record` (an MCAP bag of every message) needs "./runtime[mcap]".
    extras_require={"dds": ["cyclonedds>=0.10.5"], "record": ["mcap>=1.2", "mcap-ros2-support>=0.5"]},
    zip_safe=True,
    maintainer="lfjax maintainers",
    maintainer_email="lfjax-maintainers@example.com",
    description="ROS 2 leader (exported lfjax policy) and follower (PD law) nodes with enable, reset and a shield",
    license="MIT",
    entry_points={
        "console_scripts": [
            f"leader = {PACKAGE}.leader:main",
            f"follower = {PACKAGE}.follower:main",
        ],
    },
)
