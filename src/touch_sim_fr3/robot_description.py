"""What viewers need to draw the simulated FR3: its URDF text and the pose of every link.

ROS-free. The sim node publishes these as /robot_description and /tf
(touch_sim_fr3.ros.tf_publisher).

- ``urdf_text(probe)``: franky-sim's FR3 URDF (the same arm the MJCF comes from) cut to what the
  sim simulates -- links fr3_link0..fr3_link7 and joints fr3_joint1..fr3_joint7, no hand, no
  accelerometer frames -- plus the probe (a fixed joint at the flange, rotated like the
  MJCF's probe body) and its tip sphere. Meshes are named by absolute ``file://`` URIs into
  the installed franky-sim package: a viewer on the machine that recorded draws them, elsewhere
  the links show as frames only. Collision and inertial elements are dropped (viewers only).
- ``link_transforms(model, data)``: the parent -> child transform of each of those links,
  read from MuJoCo's own kinematics of the step just taken (body and site poses), so /tf
  shows exactly what the physics does.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from touch_sim_fr3.robot_model import (
    FLANGE_OFFSET,
    PROBE_BODY,
    PROBE_QUAT,
    ROBOT_BODY,
    TIP_SITE,
    ProbeGeometry,
    fr3_assets_dir,
)

ARM_LINKS = tuple(f"fr3_link{i}" for i in range(8))
PROBE_FRAME = "fr3_probe"
TIP_FRAME = "fr3_probe_tip"


@dataclass(frozen=True)
class LinkTransform:
    parent: str
    child: str
    translation: np.ndarray  # (3,) m, child origin in the parent frame
    rotation_xyzw: np.ndarray  # (4,) child orientation in the parent frame


def _rpy_of_quat_wxyz(q) -> str:
    w, x, y, z = q
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return f"{roll:.9g} {pitch:.9g} {yaw:.9g}"


def _fixed_link(robot, parent: str, child: str, xyz: str, rpy: str, shape: ET.Element, rgba):
    link = ET.SubElement(robot, "link", name=child)
    visual = ET.SubElement(link, "visual")
    geometry = ET.SubElement(visual, "geometry")
    geometry.append(shape)
    material = ET.SubElement(visual, "material", name=f"{child}_colour")
    ET.SubElement(material, "color", rgba=" ".join(f"{c:g}" for c in rgba))
    joint = ET.SubElement(robot, "joint", name=f"{child}_joint", type="fixed")
    ET.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)


def urdf_text(probe: ProbeGeometry) -> str:
    """The URDF of the simulated arm and probe (see the module docstring)."""
    assets = fr3_assets_dir()
    source = ET.parse(os.path.join(assets, "fr3.urdf")).getroot()
    robot = ET.Element("robot", name="fr3_touch_probe")
    keep_joints = {f"fr3_joint{i}" for i in range(1, 8)}
    for el in source:
        if el.tag == "link" and el.get("name") in ARM_LINKS:
            link = ET.SubElement(robot, "link", name=el.get("name"))
            for visual in el.findall("visual"):
                for mesh in visual.iter("mesh"):
                    path = os.path.join(assets, mesh.get("filename", ""))
                    mesh.set("filename", "file://" + os.path.abspath(path))
                link.append(visual)
        elif el.tag == "joint" and el.get("name") in keep_joints:
            robot.append(el)
    stem = max(probe.length - 0.03, 0.005)
    _fixed_link(
        robot,
        "fr3_link7",
        PROBE_FRAME,
        f"0 0 {FLANGE_OFFSET:g}",
        _rpy_of_quat_wxyz(PROBE_QUAT),
        ET.Element("cylinder", radius=f"{probe.stem_radius:g}", length=f"{stem:g}"),
        (0.3, 0.3, 0.35, 1.0),
    )
    # the stem's cylinder is centred on its frame: shift the probe frame's visual along z
    robot.find(f"link[@name='{PROBE_FRAME}']/visual").insert(
        0, ET.Element("origin", xyz=f"0 0 {stem / 2:g}", rpy="0 0 0")
    )
    _fixed_link(
        robot,
        PROBE_FRAME,
        TIP_FRAME,
        f"0 0 {probe.length:g}",
        "0 0 0",
        ET.Element("sphere", radius=f"{probe.tip_radius:g}"),
        (0.9, 0.2, 0.1, 1.0),
    )
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


class LinkPoses:
    """Reads the link transforms of ``urdf_text``'s tree from a MuJoCo model's data."""

    def __init__(self, model: mujoco.MjModel):
        def body(name: str) -> int:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if i < 0:
                raise ValueError(f"the sim's model has no body '{name}'")
            return i

        self._bodies = [
            (body(p), body(c), p, c) for p, c in zip(ARM_LINKS[:-1], ARM_LINKS[1:], strict=True)
        ]
        self._bodies.append((body("fr3_link7"), body(PROBE_BODY), "fr3_link7", PROBE_FRAME))
        self._probe = body(PROBE_BODY)
        self._tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        if self._tip < 0:
            raise ValueError(f"the sim's model has no site '{TIP_SITE}'")
        if body(ROBOT_BODY) != self._bodies[0][0]:
            raise ValueError(f"the robot base body must be '{ROBOT_BODY}'")

    @staticmethod
    def _relative(p_pos, p_mat, c_pos, c_mat) -> tuple[np.ndarray, np.ndarray]:
        R_p = p_mat.reshape(3, 3)
        t = R_p.T @ (c_pos - p_pos)
        R = R_p.T @ c_mat.reshape(3, 3)
        q_wxyz = np.zeros(4)
        mujoco.mju_mat2Quat(q_wxyz, R.reshape(-1))
        return t, np.array([q_wxyz[1], q_wxyz[2], q_wxyz[3], q_wxyz[0]])

    def transforms(self, data: mujoco.MjData) -> list[LinkTransform]:
        """parent -> child transforms of every arm link, the probe and its tip."""
        out = []
        for ip, ic, parent, child in self._bodies:
            t, q = self._relative(data.xpos[ip], data.xmat[ip], data.xpos[ic], data.xmat[ic])
            out.append(LinkTransform(parent, child, t, q))
        t, q = self._relative(
            data.xpos[self._probe],
            data.xmat[self._probe],
            data.site_xpos[self._tip],
            data.site_xmat[self._tip],
        )
        out.append(LinkTransform(PROBE_FRAME, TIP_FRAME, t, q))
        return out
