"""ament_python package set-up, usable by colcon and by plain pip.

ROS executables are small shell shims in scripts/, installed into ``lib/improper_ros/`` through
``data_files`` (pip ignores setup.cfg's ``install_scripts``, and ``ros2 run`` only looks in
``<prefix>/lib/<package>``). Each runs the python of the venv it was installed into when there is
one, else ``python3``. They are files of the source tree, not generated: colcon runs this file in
the source directory (to read data_files, and to install), so anything it wrote would land there.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "improper_ros"

# ros2 run improper_ros <exe>  ->  scripts/<exe>  ->  python -m improper_ros.nodes.<exe>_node
EXECUTABLES = ("mixer", "queue_sim", "queue_controller", "cartpole_sim", "lqr_controller", "recorder", "replay",
               "diffdrive_sim", "path_follower")


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # what the nodes declare, read from them by `make params`: `<exe> --help` prints it without starting ROS
    package_data={"improper_ros.nodes": ["declared_parameters.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/courses", glob("config/courses/*")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        (f"share/{PACKAGE}/urdf", glob("urdf/*.urdf")),
        (f"lib/{PACKAGE}", [f"scripts/{exe}" for exe in EXECUTABLES]),
    ],
    # the Python API (improper_ros, core, envs) needs numpy and scipy only; the rest serves the CLI,
    # the simulators, the bags and the plots. The ROS 2 wheels the nodes need are in requirements.txt.
    install_requires=["numpy", "scipy", "matplotlib", "pybullet", "pyyaml", "tqdm", "rosbags", "mcap", "setuptools"],
    extras_require={"gym": ["gymnasium>=1.0"], "bench": ["gymnasium>=1.0", "stable-baselines3", "torch"]},
    zip_safe=True,
    maintainer="improper_ros developers",
    maintainer_email="dev@improper-ros.invalid",
    description="Learned improper mixtures of existing controllers (ACIL) for ROS 2",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["improper-ros = improper_ros.cli:main"]},
)
