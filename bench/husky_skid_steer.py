"""Why the robot demo does not use pybullet_data's Husky: its skid steering does not turn as kinematics says.

    .venv/bin/python bench/husky_skid_steer.py

Husky (four wheels, skid steering) gets wheel speeds from (v, omega) with its own wheel radius
(0.1651 m) and track width (0.555 m, husky_description), as a diff-drive would; each command runs 3 s
from a reset at rest, and (1, 1) runs twice. Printed: the forward speed and yaw rate reached. The
bundled two-wheel robot (urdf/diffdrive.urdf) reaches the commanded values (see
test_diffdrive_robot_follows_commands_on_its_courses.py).
"""

from __future__ import annotations

import json
import math

import pybullet
import pybullet_data

WHEEL_RADIUS, TRACK_WIDTH = 0.1651, 0.555
COMMANDS = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 1.0)]


def main() -> int:
    client = pybullet.connect(pybullet.DIRECT)
    kw = {"physicsClientId": client}
    pybullet.setAdditionalSearchPath(pybullet_data.getDataPath(), **kw)
    pybullet.setGravity(0.0, 0.0, -9.81, **kw)
    pybullet.loadURDF("plane.urdf", **kw)
    husky = pybullet.loadURDF("husky/husky.urdf", [0.0, 0.0, 0.2], **kw)
    joints = {pybullet.getJointInfo(husky, j, **kw)[1].decode(): j for j in range(pybullet.getNumJoints(husky, **kw))}
    wheels = {name: j for name, j in joints.items() if name.endswith("_wheel")}
    results = []
    for v, omega in COMMANDS:
        pybullet.resetBasePositionAndOrientation(husky, [0.0, 0.0, 0.2], [0.0, 0.0, 0.0, 1.0], **kw)
        pybullet.resetBaseVelocity(husky, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], **kw)
        for _ in range(240):
            pybullet.stepSimulation(**kw)
        left = (v - omega * TRACK_WIDTH / 2) / WHEEL_RADIUS
        right = (v + omega * TRACK_WIDTH / 2) / WHEEL_RADIUS
        for _ in range(720):
            for name, joint in wheels.items():
                pybullet.setJointMotorControl2(husky, joint, pybullet.VELOCITY_CONTROL,
                                               targetVelocity=left if "left" in name else right, force=50.0, **kw)
            pybullet.stepSimulation(**kw)
        (vx, vy, _), (_, _, yaw_rate) = pybullet.getBaseVelocity(husky, **kw)
        yaw = pybullet.getEulerFromQuaternion(pybullet.getBasePositionAndOrientation(husky, **kw)[1])[2]
        results.append({"command": [v, omega], "forward_speed": vx * math.cos(yaw) + vy * math.sin(yaw),
                        "yaw_rate": yaw_rate})
    print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
