"""The F/T sensor at the probe: MuJoCo's force and torque sensors at the ``probe_ft`` site.

ROS-free. The ideal profile's wrench is this reading (less the probe's weight, as a robot's
load compensation removes it). The fr3 profile's is the FR3's estimate instead (the FR3 has
no sensor there: ``wrench_estimate``); it turns MuJoCo's sensors off (``sensors_off``), as
they cost a pass over the bodies every step (mj_rnePostConstraint: ~7 us of a ~30 us step),
and ``force`` then computes the reading on demand (for tests that compare the estimate
with it).
"""

from __future__ import annotations

import mujoco
import numpy as np

from touch_sim_fr3.robot_model import FT_SITE

_SENSORS_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


class ProbeFT:
    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData):
        self.model, self.data = model, data
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, FT_SITE)
        self._force = self._adr("probe_force")
        self._torque = self._adr("probe_torque")

    def _adr(self, name: str) -> int:
        return int(
            self.model.sensor_adr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)]
        )

    def sensors_off(self) -> None:
        self.model.opt.disableflags |= _SENSORS_OFF

    def static_wrench(self, qpos: np.ndarray) -> np.ndarray:
        """The reading of the probe held still at qpos (robot frame, (6,)): its weight."""
        d = mujoco.MjData(self.model)
        d.qpos[:] = qpos
        mujoco.mj_forward(self.model, d)
        d.qacc[:] = 0.0
        mujoco.mj_rnePostConstraint(self.model, d)
        mujoco.mj_sensorAcc(self.model, d)
        return self._wrench(d)

    def _wrench(self, d: mujoco.MjData) -> np.ndarray:
        R = d.site_xmat[self.site].reshape(3, 3)
        f = d.sensordata[self._force : self._force + 3]
        t = d.sensordata[self._torque : self._torque + 3]
        return np.concatenate([R.dot(f), R.dot(t)])

    def wrench(self) -> np.ndarray:
        """(6,) robot frame: the reading at the last step (sensors on)."""
        return self._wrench(self.data)

    def force_max_less(self, weight: np.ndarray) -> float:
        """N: the largest component of the reading's force less ``weight`` (3,), on Python
        floats (numpy's abs + max cost ~3 us a call; this runs every step)."""
        R = self.data.site_xmat[self.site].reshape(3, 3)
        adr = self._force
        fx, fy, fz = (R.dot(self.data.sensordata[adr : adr + 3]) - weight).tolist()
        return max(abs(fx), abs(fy), abs(fz))

    def force(self) -> np.ndarray:
        """N (3,), robot frame: the reading's force at the last step, also with the sensors
        off (then computed here, from the step's accelerations and constraint forces)."""
        m, d = self.model, self.data
        off = m.opt.disableflags & _SENSORS_OFF
        if off:
            m.opt.disableflags &= ~_SENSORS_OFF
            mujoco.mj_rnePostConstraint(m, d)
            mujoco.mj_sensorAcc(m, d)
            m.opt.disableflags |= off
        return self.wrench()[:3]
