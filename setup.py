"""ament_python package: colcon installs executables to lib/robotctl_ros (setup.cfg)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "robotctl_ros"

#: the classes this package declares in each role's entry-point group ``robotctl_ros.<role>``
#: (robotctl_ros.registry): a scenario's ``kind`` names one; a user's own package declares its
#: classes in the same groups (docs/extending.md). Every law also gets its executable
#: (``ros2 run robotctl_ros <law>``: the generic controller node dedicated to that law).
PLUGINS = {
    "laws": {
        "rbfnn_fuzzy_smc": "robotctl_ros.control.rbfnn_fuzzy_smc:RbfnnFuzzySmc",
        "smc": "robotctl_ros.control.smc:SignSmc",
        "ismc": "robotctl_ros.control.ismc:Ismc",
        "afismc": "robotctl_ros.control.ismc:Afismc",
        "absmc_qf": "robotctl_ros.control.absmc:AbsmcQf",
        "absmc_blf": "robotctl_ros.control.absmc:AbsmcBlf",
        "pd": "robotctl_ros.control.pd:Pd",
        "fs_impedance": "robotctl_ros.control.fs_impedance:FsImpedance",
        "voltage_impedance": "robotctl_ros.control.voltage_impedance:VoltageImpedance",
        "flexible_impedance": "robotctl_ros.control.flexible_impedance:FlexibleImpedance",
        "rigid_impedance": "robotctl_ros.control.flexible_impedance:RigidImpedance",
        "pd_gravity": "robotctl_ros.control.baselines:PdGravity",
        "computed_torque": "robotctl_ros.control.baselines:ComputedTorque",
    },
    "plants": {
        "scara": "plant_sim.plants.rigid:ScaraPlant",
        "planar3": "plant_sim.plants.rigid:Planar3Plant",
        "flexible_link": "plant_sim.plants.flexible:FlexibleLinkPlant",
        "puma560_pmdc": "plant_sim.plants.puma:PumaPmdcPlant",
        "two_link_flexible": "plant_sim.plants.two_link_flexible:TwoLinkFlexiblePlant",
        "urdf": "plant_sim.plants.urdf:UrdfPlant",
        "mujoco": "plant_sim.plants.mujoco:MujocoPlant",
    },
    "references": {
        "sinusoid": "robotctl_ros.reference.sinusoid:Sinusoid",
        "planar_circle": "robotctl_ros.reference.planar_circle:PlanarCircle",
        "task_circle": "robotctl_ros.reference.task_circle:TaskCircle",
        "task_line": "robotctl_ros.reference.task_line:TaskLine",
        "hold": "robotctl_ros.reference.hold:Hold",
        "joint_via_points": "robotctl_ros.reference.via_points:JointViaPoints",
        "trajectory": "robotctl_ros.reference.trajectory:Trajectory",
        "fourier": "robotctl_ros.reference.fourier:FourierSeries",
    },
    "models": {
        "scara": "robotctl_ros.models.scara:ScaraModel",
        "planar3": "robotctl_ros.models.planar3:Planar3Model",
        "puma560": "robotctl_ros.models.puma560:Puma560Model",
        "two_link_flexible": "robotctl_ros.models.two_link_flexible:TwoLinkFlexibleModel",
        "urdf": "robotctl_ros.models.urdf:UrdfModel",
    },
    "observers": {
        "flexible_link": "robotctl_ros.observers.flexible_link:FlexibleLinkObserver",
    },
}

EXECUTABLES = [
    "plant_sim = robotctl_ros.nodes.plant_node:main",
    "controller = robotctl_ros.nodes.executables:controller",
    "flexible_observer = robotctl_ros.nodes.observer_node:main",
    "example_driver = robotctl_ros.nodes.driver_node:main",
    "control_loop = robotctl_ros.nodes.loop_node:main",
    "live_view = robotctl_ros.nodes.live_node:main",
    "recorder = robotctl_ros.nodes.executables:recorder",
    "robotctl = robotctl_ros.cli:main",
] + [f"{law} = robotctl_ros.nodes.executables:{law}" for law in PLUGINS["laws"]]


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["robotctl_ros", "robotctl_ros.*", "plant_sim",
                                    "plant_sim.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/arms", sorted(glob(f"{PACKAGE}/arms/*.urdf")
                                         + glob(f"{PACKAGE}/arms/*.xml"))),
    ],
    # the shipped arms' URDFs and MuJoCo scene (package://robotctl_ros/arms/<file>), the
    # example trajectories (package://robotctl_ros/trajectories/<file>)
    package_data={PACKAGE: ["arms/*.urdf", "arms/*.xml", "trajectories/*.yaml",
                           "trajectories/*.csv"]},
    # the ranges the tests cover: the oldest (requirements-oldest.txt, Python 3.12, as Ubuntu
    # 24.04 + Jazzy) to the newest (requirements.lock); ROS installs take numpy, PyYAML,
    # matplotlib, numba and Pinocchio from apt via rosdep (package.xml)
    install_requires=["numpy>=1.26", "PyYAML>=6.0.1", "matplotlib>=3.8", "numba>=0.59.1",
                      "pin>=2.7",
                      # bags: written with mcap's writer, read with rosbags (bounded: a
                      # newer major is tried here before the range moves)
                      "mcap>=1.6,<2", "rosbags>=0.11.9,<0.12", "mcap-ros2-support>=0.6,<0.7"],
    extras_require={"sweep": ["pyarrow>=21", "distributed>=2026.8"],
                    "live": ["foxglove-sdk>=0.30"],
                    # the URDFs of real arms the URDF kernels are also tested against
                    "arms-test": ["example-robot-data>=4"],
                    # MuJoCo as a second plant engine (plant kind mujoco)
                    "mujoco": ["mujoco>=3.2"]},
    zip_safe=True,
    maintainer="robotctl_ros maintainers",
    maintainer_email="maintainers@robotctl.dev",
    description="Robot-manipulator control laws from papers as ROS 2 control loops",
    license="Apache-2.0",
    python_requires=">=3.11",
    entry_points={
        "console_scripts": EXECUTABLES,
        **{f"{PACKAGE}.{role}": [f"{name} = {target}" for name, target in classes.items()]
           for role, classes in PLUGINS.items()},
    },
)
