"""ament_python package: colcon installs executables to lib/robotctl_ros (setup.cfg)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "robotctl_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["robotctl_ros", "robotctl_ros.*", "plant_sim",
                                    "plant_sim.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
    ],
    # the ranges the tests cover: the oldest (requirements-oldest.txt, Python 3.12, as Ubuntu
    # 24.04 + Jazzy) to the newest (requirements.lock); ROS installs take numpy, PyYAML,
    # matplotlib, numba and Pinocchio from apt via rosdep (package.xml)
    install_requires=["numpy>=1.26", "PyYAML>=6.0.1", "matplotlib>=3.8", "numba>=0.59.1",
                      "pin>=2.7", "rosbags>=0.11.9", "mcap-ros2-support>=0.6"],
    extras_require={"sweep": ["pyarrow>=21", "distributed>=2026.8"],
                    "live": ["foxglove-sdk>=0.30"]},
    zip_safe=True,
    maintainer="robotctl_ros maintainers",
    maintainer_email="maintainers@robotctl.dev",
    description="Robot-manipulator control laws from papers as ROS 2 control loops",
    license="Apache-2.0",
    python_requires=">=3.11",
    entry_points={
        "console_scripts": [
            "plant_sim = plant_sim.node:main",
            "rbfnn_fuzzy_smc = robotctl_ros.nodes.executables:rbfnn_fuzzy_smc",
            "smc = robotctl_ros.nodes.executables:smc",
            "ismc = robotctl_ros.nodes.executables:ismc",
            "afismc = robotctl_ros.nodes.executables:afismc",
            "absmc_qf = robotctl_ros.nodes.executables:absmc_qf",
            "absmc_blf = robotctl_ros.nodes.executables:absmc_blf",
            "pd = robotctl_ros.nodes.executables:pd",
            "fs_impedance = robotctl_ros.nodes.executables:fs_impedance",
            "voltage_impedance = robotctl_ros.nodes.executables:voltage_impedance",
            "flexible_impedance = robotctl_ros.nodes.executables:flexible_impedance",
            "rigid_impedance = robotctl_ros.nodes.executables:rigid_impedance",
            "flexible_observer = robotctl_ros.nodes.observer_node:main",
            "example_driver = robotctl_ros.nodes.driver_node:main",
            "control_loop = robotctl_ros.nodes.loop_node:main",
            "live_view = robotctl_ros.nodes.live_node:main",
            "recorder = robotctl_ros.nodes.executables:recorder",
            "robotctl = robotctl_ros.cli:main",
        ],
    },
)
