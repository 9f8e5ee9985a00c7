"""Where the cartpole URDFs are: bundled by name ('gym', 'paper') or any file path.

Apart from envs/cartpole so that a node can check a `urdf` value without importing pybullet
(which prints its build banner on import).
"""

from __future__ import annotations

import sys
from pathlib import Path

URDF_FILES = {"gym": "cartpole.urdf", "paper": "cartpole_long.urdf"}


def find_urdf(name: str) -> Path:
    """Path of a bundled URDF ('gym', 'paper' or a file name) or of a given file path.

    Looks in the source tree first (running from a checkout), then in the
    installed share directory (colcon or pip install).
    """
    candidate = Path(URDF_FILES.get(name, name))
    if candidate.is_file():
        return candidate
    search = [Path(__file__).resolve().parents[2] / "urdf"]
    try:
        from ament_index_python.packages import get_package_share_directory

        search.append(Path(get_package_share_directory("improper_ros")) / "urdf")
    except Exception:  # noqa: BLE001 - no ament index outside a ROS install
        pass
    search.append(Path(sys.prefix) / "share" / "improper_ros" / "urdf")
    for folder in search:
        if (folder / candidate.name).is_file():
            return folder / candidate.name
    raise FileNotFoundError(f"cartpole URDF {name!r} not found in {[str(s) for s in search]}")
