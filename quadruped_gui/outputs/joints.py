"""What a sampled plan asks of a robot's joints, for the CSV and the timeline (numpy only).

For a result whose model has legs (``model.robot``), the joint angles of each leg at each
sample by the inverse kinematics of ``model.kinematics`` (the foot's centre ``foot_radius``
above the contact point along the world's vertical, relative to the hip in the body frame),
and the joint torques holding the sample's contact force, ``τ = Jᵀ(q)·(−Rᵀf)`` (zero where the
foot carries no force).  ``check`` computes the same with its own code
(``verify/robot_limits.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import kinematics
from ..model.robot import JOINTS
from ..srbd import LEGS, quat_to_rot


@dataclass(frozen=True)
class PlanJoints:
    """At N samples: ``q`` (N, 4, 3) rad and ``tau`` (N, 4, 3) N·m, legs LF LH RF RH, joints
    haa hfe kfe; ``limit`` (4, 3) N·m the torque limits; ``ratio`` (N, 4) each leg's largest
    ``|τ| / limit`` over its joints; ``reachable`` (N, 4)."""

    q: np.ndarray
    tau: np.ndarray
    limit: np.ndarray
    reachable: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        return (np.abs(self.tau) / self.limit).max(axis=-1)


def robot_of(result: dict):
    """The ``model.robot.Robot`` of a validated result, or None when its model has no legs."""
    scn = result.get("scenario_obj")
    model = getattr(scn, "model", None)
    return getattr(model, "robot", None)


def column_names() -> list[str]:
    """``q_LF_haa`` … ``q_RH_kfe``, then ``tau_LF_haa`` … ``tau_RH_kfe``."""
    return ([f"q_{leg}_{j}" for leg in LEGS for j in JOINTS]
            + [f"tau_{leg}_{j}" for leg in LEGS for j in JOINTS])


def plan_joints(robot, p, quat, feet, forces) -> PlanJoints:
    """Joint angles and torques of samples: CoM ``p`` (N, 3), ``quat`` (N, 4), ``feet`` (N, 4, 3)
    contact points and ``forces`` (N, 4, 3) world frame (None: no torques)."""
    rot = quat_to_rot(np.asarray(quat, float) / np.linalg.norm(quat, axis=-1, keepdims=True))
    n = len(p)
    q = np.zeros((n, 4, 3))
    tau = np.zeros((n, 4, 3))
    ok = np.ones((n, 4), bool)
    for i, name in enumerate(LEGS):
        leg = robot.leg(name)
        centre = np.asarray(feet)[:, i] + np.array([0.0, 0.0, leg.foot_radius]) - p
        rel = np.einsum("nji,nj->ni", rot, centre) - np.array(leg.hip)
        ik = kinematics.inverse_kinematics(leg, rel)
        q[:, i], ok[:, i] = ik.q, ik.reachable
        if forces is not None:
            tau[:, i] = kinematics.joint_torques(leg, ik.q, np.asarray(forces)[:, i], rot)
    limit = np.array([robot.leg(name).torque_limit for name in LEGS])
    return PlanJoints(q=q, tau=tau, limit=limit, reachable=ok)


def samples_joints(robot, s) -> PlanJoints:
    """``plan_joints`` of a ``scene.sampler.PlanSamples``."""
    return plan_joints(robot, s.p, s.q, s.feet, s.forces)
