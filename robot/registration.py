"""The Gymnasium ids of the SoftArm tasks, registered by ``import cortexsim.robot``.

Only entry-point strings: registering imports neither the environments nor the
controllers they use, so the robot world's package stays below its tasks.
"""

from __future__ import annotations

import gymnasium

REACH_ID = "cortexsim/SoftArmReach-v0"   # cortexsim.robot.env.SoftArmReachEnv
GRASP_ID = "cortexsim/SoftArmGrasp-v0"   # cortexsim.robot.grasp_env.SoftArmGraspEnv


def register() -> None:
    """Register ``cortexsim/SoftArmReach-v0`` and ``cortexsim/SoftArmGrasp-v0`` with Gymnasium (idempotent)."""
    for env_id, entry_point in ((REACH_ID, "cortexsim.robot.env:SoftArmReachEnv"),
                                (GRASP_ID, "cortexsim.robot.grasp_env:SoftArmGraspEnv")):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)
