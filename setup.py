"""ament_python package set-up, usable by colcon and by plain pip.

ROS executables are installed as small shims into ``lib/improper_ros/`` through
``data_files`` (pip ignores setup.cfg's ``install_scripts``, and ``ros2 run``
only looks in ``<prefix>/lib/<package>``). Each shim runs the python of the
venv it was installed into when there is one, else ``python3``.
"""

from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "improper_ros"

# ros2 run improper_ros <exe>  ->  python -m improper_ros.nodes.<module>
EXECUTABLES = {
    "mixer": "mixer_node",
    "queue_sim": "queue_sim_node",
    "queue_controller": "queue_controller_node",
    "cartpole_sim": "cartpole_sim_node",
    "lqr_controller": "lqr_controller_node",
    "recorder": "recorder_node",
    "replay": "replay_node",
}

SHIM = """#!/bin/sh
# ros2 run shim for improper_ros: prefer the venv python of this install prefix.
prefix="$(cd "$(dirname "$0")/../.." && pwd)"
if [ -x "$prefix/bin/python" ]; then py="$prefix/bin/python"; else py=python3; fi
exec "$py" -m {package}.nodes.{module} "$@"
"""


def write_shims() -> list[str]:
    shim_dir = Path("build") / "shims"
    shim_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for exe, module in EXECUTABLES.items():
        path = shim_dir / exe
        path.write_text(SHIM.format(package=PACKAGE, module=module))
        path.chmod(0o755)
        paths.append(str(path))
    return paths


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        (f"share/{PACKAGE}/urdf", glob("urdf/*.urdf")),
        (f"lib/{PACKAGE}", write_shims()),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="improper_ros developers",
    maintainer_email="dev@improper-ros.invalid",
    description="Learned improper mixtures of existing controllers (ACIL) for ROS 2",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["improper-ros = improper_ros.cli:main"]},
)
