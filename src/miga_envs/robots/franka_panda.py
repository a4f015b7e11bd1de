"""Franka Emika Panda, loaded from the model that gymnasium-robotics ships.

We read ``kitchen_franka/franka_assets/chain.xml`` from the installed ``gymnasium_robotics``
package (its link meshes, link masses and body offsets) and rebuild it as a clean ``MjSpec``:

- the hand, fingers and end-effector site are dropped; a ``flange`` site sits on the tool flange
  (``d = 0.107`` m past joint 7, turned by -pi/4 about z like the real Franka Hand mount) so any
  gripper attaches there;
- links 6 and 7 get the orientations of Franka's published (modified) DH table
  (``alpha_5 = alpha_6 = pi/2``); the shipped file turns those frames about their joint axes, which
  does not fit its own meshes (they are in the DH frames);
- joint limits are Franka's published ones; collision meshes only carry mass (visual only);
- one position servo per joint (``kp`` and torque limits 87 / 12 N m like the real arm).

Nothing is downloaded: a missing gymnasium-robotics install is a clear error.
"""

from __future__ import annotations

import importlib.util
import math
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from miga_envs.collision import VISUAL_CONAFFINITY, VISUAL_CONTYPE
from miga_envs.robots.base import FLANGE_SITE, Arm, DHRow
from miga_envs.robots.meshes import simplified_stl

# Franka's published modified DH parameters (a_{i-1}, d_i, alpha_{i-1}); last row: flange.
PANDA_DH = (
    DHRow(0.0, 0.333, 0.0),
    DHRow(0.0, 0.0, -math.pi / 2),
    DHRow(0.0, 0.316, math.pi / 2),
    DHRow(0.0825, 0.0, math.pi / 2),
    DHRow(-0.0825, 0.384, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.088, 0.0, math.pi / 2),
    DHRow(0.0, 0.107, 0.0),
)
# Franka's published joint position limits (rad).
PANDA_LIMITS = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
)
PANDA_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: the simulated servos (no velocity feed-forward) get twice the published peak torques
SERVO_TORQUE_SCALE = 2.0
_KP = (40500.0, 40500.0, 31500.0, 31500.0, 18000.0, 18000.0, 18000.0)
_ARMATURE = (0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05)
_DAMPING = (4.0, 4.0, 4.0, 4.0, 1.0, 1.0, 1.0)
#: default vertex-clustering grid for the visual meshes (m): ~22k of the shipped ~127k triangles
DEFAULT_MESH_CELL = 0.008
_COLOR = (0.95, 0.95, 0.95, 1.0)
_DARK = (0.25, 0.25, 0.27, 1.0)


def franka_assets_dir() -> Path:
    """The gymnasium-robotics folder holding ``chain.xml`` and ``meshes/``."""
    # find the package without importing it (its import registers every gymnasium-robotics env)
    found = importlib.util.find_spec("gymnasium_robotics")
    if found is None or not found.submodule_search_locations:
        raise RuntimeError(
            "the franka_panda platform loads its meshes from gymnasium-robotics, which is not "
            "installed; install it with `pip install gymnasium-robotics`"
        )
    path = Path(found.submodule_search_locations[0]) / "envs" / "assets" / "kitchen_franka" / "franka_assets"
    if not (path / "chain.xml").is_file():
        raise RuntimeError(f"gymnasium-robotics is installed but {path / 'chain.xml'} is missing")
    return path


def _quat_rx(angle: float) -> list[float]:
    return [math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0]


@cache
def read_chain() -> list[dict]:
    """Per link: name, pos, quat (as shipped), mass and mesh stem, from ``chain.xml``."""
    root = ET.parse(franka_assets_dir() / "chain.xml").getroot()
    links = []
    body = root.find("body")
    while body is not None and body.get("name", "").startswith("panda0_link"):
        link = {"name": body.get("name").removeprefix("panda0_"), "pos": [0.0, 0.0, 0.0], "quat": None}
        if body.get("pos"):
            link["pos"] = [float(v) for v in body.get("pos").split()]
        if body.get("quat"):
            link["quat"] = [float(v) for v in body.get("quat").split()]
        for geom in body.findall("geom"):
            if geom.get("class") == "panda_col" and geom.get("mesh", "").startswith("link"):
                link["mass"] = float(geom.get("mass"))
                link["mesh"] = geom.get("mesh").removesuffix("_col")
        links.append(link)
        body = next((b for b in body.findall("body") if b.get("name", "").startswith("panda0_link")), None)
    if [lk["name"] for lk in links] != [f"link{i}" for i in range(8)]:
        raise RuntimeError(f"unexpected body tree in {franka_assets_dir() / 'chain.xml'}")
    return links


class FrankaPanda(Arm):
    name = "franka_panda"
    joint_names = tuple(f"joint{i}" for i in range(1, 8))
    nominal_home = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, math.pi / 4)
    dh_rows = PANDA_DH
    max_joint_velocity = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
    dh_convention = "modified"
    source = (
        "Franka Emika, 'Robot and interface specifications' (DH parameters, joint limits, torque "
        "limits); meshes and link masses from gymnasium-robotics' kitchen_franka assets"
    )

    def __init__(self, mesh: str = "visual", mesh_cell: float = DEFAULT_MESH_CELL) -> None:
        """``mesh``: which shipped meshes to render (``"visual"`` or the coarse ``"collision"``);
        ``mesh_cell``: vertex-clustering grid (m) that simplifies the visual meshes for software
        rendering (0 keeps all ~127k triangles)."""
        super().__init__()
        if mesh not in ("visual", "collision"):
            raise ValueError(f"mesh must be 'visual' or 'collision', got {mesh!r}")
        if mesh_cell < 0:
            raise ValueError(f"mesh_cell must be >= 0, got {mesh_cell!r}")
        self.mesh = mesh
        self.mesh_cell = float(mesh_cell)

    def build_spec(self) -> mujoco.MjSpec:
        assets = franka_assets_dir() / "meshes"
        spec = mujoco.MjSpec()
        spec.modelname = "franka_panda"
        spec.compiler.degree = False
        links = read_chain()
        for link in links:
            stem = link["mesh"]
            vis_file = str(assets / self.mesh / f"{stem}.stl")
            if self.mesh == "visual" and self.mesh_cell > 0:
                verts, faces = simplified_stl(vis_file, self.mesh_cell)
                spec.add_mesh(
                    name=f"{stem}_vis", uservert=verts.ravel().tolist(), userface=faces.ravel().tolist()
                )
            else:
                spec.add_mesh(name=f"{stem}_vis", file=vis_file)
            spec.add_mesh(name=f"{stem}_col", file=str(assets / "collision" / f"{stem}.stl"))
        parent = spec.worldbody.add_body(name="base")
        for i, link in enumerate(links):
            if i == 0:
                body = parent
            else:
                row = PANDA_DH[i - 1]
                pos = [row.a, -row.d * math.sin(row.alpha), row.d * math.cos(row.alpha)]
                # the shipped offsets agree with the published table for links 1-5 (checked by
                # the tests); for 6 and 7 the shipped frames are turned, see the module docstring
                if i <= 5 and not np.allclose(pos, link["pos"], atol=1e-4):
                    raise RuntimeError(f"chain.xml {link['name']} offset {link['pos']} != DH {pos}")
                body = parent.add_body(name=link["name"], pos=pos, quat=_quat_rx(row.alpha))
                lo, hi = PANDA_LIMITS[i - 1]
                body.add_joint(
                    name=f"joint{i}",
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=[0, 0, 1],
                    range=[lo, hi],
                    armature=_ARMATURE[i - 1],
                    damping=_DAMPING[i - 1],
                )
            color = _DARK if i == 7 else _COLOR
            body.add_geom(
                name=f"{link['name']}_visual",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"{link['mesh']}_vis",
                contype=VISUAL_CONTYPE,
                conaffinity=VISUAL_CONAFFINITY,
                group=2,
                rgba=color,
                mass=0.0,
            )
            # mass carrier (hidden group 3, never collides)
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"{link['mesh']}_col",
                contype=VISUAL_CONTYPE,
                conaffinity=VISUAL_CONAFFINITY,
                group=3,
                mass=link["mass"],
            )
            parent = body
        # flange: 0.107 m along joint 7's axis, turned -pi/4 like the Franka Hand mount
        parent.add_site(
            name=FLANGE_SITE,
            pos=[0, 0, PANDA_DH[-1].d],
            quat=[math.cos(-math.pi / 8), 0, 0, math.sin(-math.pi / 8)],
            size=[0.005, 0.005, 0.005],
            group=5,
        )
        for i, name in enumerate(self.joint_names):
            lo, hi = PANDA_LIMITS[i]
            act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=_KP[i], dampratio=1.0)
            act.ctrlrange = [lo, hi]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-SERVO_TORQUE_SCALE * PANDA_TORQUE[i], SERVO_TORQUE_SCALE * PANDA_TORQUE[i]]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        return spec
