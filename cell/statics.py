"""Static joint torques of one YouBot arm: its own links' weight plus a held load.

What the arm's actuators must supply to hold a configuration still, from MuJoCo on the robot
model itself: the gravity torques of the links (`mj_rne` at zero velocity and acceleration,
the torques the model's actuator gravity compensation applies) plus J^T of the held load's
weight at its centre of mass, on the five arm joints. Divided by the joints' efforts (the
model's `actuatorfrcrange`, the URDF's 9.5, 9.5, 6, 2, 1 N m) they say how loaded each joint
is; physics clamps the same sum at the same efforts, so planning and execution agree.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from assembly_cell.cell.world import CONFIG_DIM, GRIPPER_BODY
from assembly_cell.models import YOUBOT_XML
from assembly_cell.scenarios.errors import InputError

ARM_JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5")


class ArmStatics:
    """Static arm torques of configurations q = (x, y, yaw, q1..q5) of the robot model at the
    world origin (the frame the cell's configurations are given in)."""

    def __init__(self, robot_xml: Path = YOUBOT_XML):
        self.m = mujoco.MjModel.from_xml_path(str(robot_xml))
        self.d = mujoco.MjData(self.m)
        joints = [self.m.joint(n).id for n in ("base_x", "base_y", "base_yaw", *ARM_JOINTS)]
        self.qadr = self.m.jnt_qposadr[joints]
        self.arm = self.m.jnt_dofadr[joints[3:]]
        self.effort = np.abs(self.m.jnt_actfrcrange[joints[3:], 1]).copy()
        self.effort.setflags(write=False)
        if np.any(self.effort <= 0):
            raise InputError(f"{robot_xml}: every arm joint needs an actuatorfrcrange (effort)")
        self.gripper = self.m.body(GRIPPER_BODY).id
        self.jacp = np.zeros((3, self.m.nv))
        self.jacr = np.zeros((3, self.m.nv))
        self.bias = np.zeros(self.m.nv)
        self._qpos_at = _as_slice(self.qadr) or self.qadr
        self._arm_at = _as_slice(self.arm) or self.arm

    def _static(self, q, weight: np.ndarray | None, com) -> np.ndarray:
        """The arm joints' static torques at q (8) with the load's weight (N, world) at com,
        or none: one pass of MuJoCo's kinematics and inverse dynamics at rest."""
        m, d = self.m, self.d
        d.qpos[self._qpos_at] = q
        d.qvel[:] = 0.0
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self.bias)
        tau = self.bias[self._arm_at]
        if weight is None:
            return tau.copy()
        mujoco.mj_jac(m, d, self.jacp, None, com, self.gripper)
        return tau - self.jacp[:, self.arm].T @ weight

    def _weight(self, load_kg: float, load_com):
        """(weight (N, world), centre (m, world)) of a held load, or (None, None) for none."""
        if load_kg <= 0.0:
            return None, None
        return load_kg * self.m.opt.gravity, np.asarray(load_com, dtype=float)

    def torques(self, q, load_kg: float = 0.0, load_com=None) -> np.ndarray:
        """The five arm joints' static torques (N m) holding q with `load_kg` at `load_com`
        (world, m) carried by the gripper."""
        q = np.asarray(q, dtype=float)
        if q.shape != (CONFIG_DIM,):
            raise InputError(f"a configuration has {CONFIG_DIM} numbers, got shape {q.shape}")
        return self._static(q, *self._weight(load_kg, load_com))

    def load(self, q, load_kg: float = 0.0, load_com=None) -> np.ndarray:
        """|torque| / effort of the five arm joints (1.0 = a joint at its effort)."""
        return np.abs(self.torques(q, load_kg, load_com)) / self.effort

    def loads(self, qs, load_kg: float = 0.0, load_com=None) -> np.ndarray:
        """`load` of N configurations (N, 8) holding the same load: (N, 5), each row as `load`
        gives it (the same MuJoCo calls, without the per-call checks)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, CONFIG_DIM)
        weight, com = self._weight(load_kg, load_com)
        out = np.empty((len(qs), len(self.arm)))
        for i, q in enumerate(qs):
            out[i] = self._static(q, weight, com)
        return np.abs(out) / self.effort

    def wrench_loads(self, qs, forces, moments, points) -> np.ndarray:
        """|torque| / effort (N, 5) of N configurations (N, 8), configuration i holding a load
        by applying force forces[i] (N) at points[i] and moment moments[i] (N m), world frame:
        one holder's share of an assembly held by several. The load pushes back on the
        gripper, so the joints supply the links' gravity torques plus J^T (force, moment)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, CONFIG_DIM)
        forces = np.asarray(forces, dtype=float).reshape(-1, 3)
        moments = np.asarray(moments, dtype=float).reshape(-1, 3)
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.empty((len(qs), len(self.arm)))
        m, d = self.m, self.d
        for i, q in enumerate(qs):
            tau = self._static(q, None, None)
            mujoco.mj_jac(m, d, self.jacp, self.jacr, points[i], self.gripper)
            out[i] = (
                tau + self.jacp[:, self.arm].T @ forces[i] + self.jacr[:, self.arm].T @ moments[i]
            )
        return np.abs(out) / self.effort


def _as_slice(index: np.ndarray) -> slice | None:
    """The consecutive addresses `index` as a slice (a view, cheaper to index), else None."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return None
