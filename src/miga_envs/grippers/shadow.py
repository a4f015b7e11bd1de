"""The Shadow Dexterous Hand, loaded at run time from gymnasium-robotics' assets.

The hand (wrist, palm, five fingers, its coupling tendons, contact pairs and 20 position
actuators) is used as shipped by gymnasium-robotics; :meth:`ShadowHand.build_spec` only re-mounts
it: the forearm's geometry is removed (its mass is kept as a lumped "motor pack" in the mount, so
the whole tool weighs what the taxonomy says, 4.3 kg), a flange adapter is added, and the hand is
turned palm down (palm normal along the flange axis, fingers along base +x, thumb on the -y side).
Collision bits are remapped to miga_envs.collision; touch and joint sensors and the user fields
are dropped.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco
import numpy as np

from miga_envs.collision import VISUAL_CONAFFINITY, VISUAL_CONTYPE
from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import (
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    PROVISIONAL_GRASP,
    GripperError,
    check_collision_bits,
)


def gymnasium_robotics_assets() -> Path:
    """The installed gymnasium-robotics asset folder (found without importing the package)."""
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise GripperError("shadow_hand needs the gymnasium-robotics package (its Shadow hand assets)")
    path = Path(next(iter(spec.submodule_search_locations))) / "envs" / "assets"
    if not (path / "hand" / "robot.xml").exists():
        raise GripperError(f"no Shadow hand model under {path / 'hand'}")
    return path


# shadow palm frame (fingers +z, palm normal -y, thumb side +x) -> base frame (fingers +x,
# palm normal +z, thumb side -y)
_R_MOUNT = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
_WRIST_POS = (-0.072, 0.0, 0.0411)  # wrist joint centre in the base frame
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
_UNUSED_ASSETS = ("robot0:texplane", "robot0:texgeom", "robot0:MatGnd", "robot0:object", "floor_mat")

# actuator order of the shipped model
ACTUATORS = (
    "A_WRJ1", "A_WRJ0",
    "A_FFJ3", "A_FFJ2", "A_FFJ1",
    "A_MFJ3", "A_MFJ2", "A_MFJ1",
    "A_RFJ3", "A_RFJ2", "A_RFJ1",
    "A_LFJ4", "A_LFJ3", "A_LFJ2", "A_LFJ1",
    "A_THJ4", "A_THJ3", "A_THJ2", "A_THJ1", "A_THJ0",
)  # fmt: skip


def _quat(mat: np.ndarray) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, float).flatten())
    return q.tolist()


class ShadowHand(ServoGripper):
    """Shadow Dexterous Hand (gymnasium-robotics model), palm down, driven by a grasp synergy.

    20 position servos (2 wrist, 18 finger; each finger's distal joint follows the middle one
    through the model's coupling tendon). The synergy is a straight line in actuator space from
    the open hand (command -1) to a power grasp (+1); the wrist is held straight.
    """

    name = "shadow_hand"
    actuation_time = 0.8
    #: power grasp 2 cm towards the fingers and 2 cm up; the thumb opposes the fingers along tcp
    #: y; pushes with the open hand (its fist curls up behind the tcp, above a thin plate's
    #: edge); finger values provisional (not measured)
    grasp = PROVISIONAL_GRASP.replace(
        lift_speed=0.005, power_offset=(0.02, 0.02), opposition_axis="y", push_open=True
    )
    wrist_kp = 30.0
    #: synergy end points, {actuator name: (open, closed)}; unlisted actuators stay at 0
    #: (tuned in simulation for a top-down grasp of a 5 cm box: the four fingers curl over the
    #: far side while the thumb, reaching diagonally under the palm, closes in as a stop on the
    #: near side; the box ends up caged between them, tilted against the palm)
    synergy = {
        "A_FFJ2": (0.0, 1.46), "A_FFJ1": (0.0, 1.0),
        "A_MFJ2": (0.0, 1.46), "A_MFJ1": (0.0, 1.0),
        "A_RFJ2": (0.0, 1.46), "A_RFJ1": (0.0, 1.0),
        "A_LFJ2": (0.0, 1.46), "A_LFJ1": (0.0, 1.0),
        "A_THJ4": (0.825, 0.825), "A_THJ3": (0.56, 1.1), "A_THJ2": (0.209, 0.209),
        "A_THJ1": (-0.524, -0.524), "A_THJ0": (-0.339, -0.339),
    }  # fmt: skip
    opening_joints = tuple((f"robot0:{f}J2", 0.0, 1.46) for f in ("FF", "MF", "RF", "LF"))
    #: where the object's centre sits for a grasp: under the proximal phalanges, 6 mm below the palm
    tcp_pos = (0.085, 0.0, 0.083)
    #: wrist camera (base frame) for miga_envs.scene: beside the palm, looking past the fingers
    wrist_camera_pos = (0.0, 0.09, 0.03)
    wrist_camera_target = (0.085, 0.0, 0.2)

    @property
    def ctrl_open(self) -> tuple[float, ...]:
        return tuple(self.synergy.get(a, (0.0, 0.0))[0] for a in ACTUATORS)

    @property
    def ctrl_closed(self) -> tuple[float, ...]:
        return tuple(self.synergy.get(a, (0.0, 0.0))[1] for a in ACTUATORS)

    def build_spec(self) -> mujoco.MjSpec:
        assets = gymnasium_robotics_assets()
        hand = assets / "hand"
        xml = f"""<mujoco model="shadow_hand">
  <compiler angle="radian" meshdir="{assets / "stls" / "hand"}" texturedir="{assets / "textures"}"/>
  <include file="{hand / "shared.xml"}"/>
  <asset><include file="{hand / "shared_asset.xml"}"/></asset>
  <worldbody><include file="{hand / "robot.xml"}"/></worldbody>
</mujoco>"""
        spec = mujoco.MjSpec.from_string(xml)
        # strip what a mounted gripper does not need
        for t in list(spec.textures):
            if t.name in _UNUSED_ASSETS or t.type == mujoco.mjtTexture.mjTEXTURE_SKYBOX:
                spec.delete(t)
        for mat in list(spec.materials):
            if mat.name in _UNUSED_ASSETS:
                spec.delete(mat)
        for s in list(spec.sensors):
            spec.delete(s)
        for group in (spec.actuators, spec.joints, spec.tendons, spec.sites, spec.geoms, spec.bodies):
            for el in group:
                el.userdata = []
        spec.nuser_actuator = spec.nuser_jnt = spec.nuser_tendon = spec.nuser_site = spec.nuser_sensor = -1
        spec.nuser_body = spec.nuser_geom = -1
        spec.njmax = spec.nconmax = spec.nstack = -1  # the scene decides its own sizes

        mount, forearm = spec.body("robot0:hand mount"), spec.body("robot0:forearm")
        wrist = spec.body("robot0:wrist")
        for g in list(forearm.geoms):
            spec.delete(g)
        # the mount becomes the base (flange frame); the forearm body becomes the jointless
        # palm-down adapter frame holding the lumped forearm mass
        mount.name, mount.pos, mount.quat = "base", [0, 0, 0], [1, 0, 0, 0]
        forearm.pos, forearm.quat = list(_WRIST_POS), _quat(_R_MOUNT)
        wrist.pos = [0, 0, 0]
        for b in (mount, forearm, wrist):  # drop the authored euler angles: the quats rule
            b.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        hand_mass = 0.911  # wrist + palm + fingers of the shipped model
        mount.mass = self.instance.mass_kg - hand_mass
        mount.ipos, mount.inertia = [-0.085, 0.0, 0.03], [0.004, 0.006, 0.006]
        mount.explicitinertial = True
        forearm.mass, forearm.inertia, forearm.ipos = 0.0, [0, 0, 0], [0, 0, 0]
        col = {"contype": GRIPPER_CONTYPE, "conaffinity": GRIPPER_CONAFFINITY}
        vis = {"contype": VISUAL_CONTYPE, "conaffinity": VISUAL_CONAFFINITY}
        dark = [0.18, 0.18, 0.2, 1]
        mount.add_geom(name="flange", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.0315, 0.006, 0],
                       pos=[0, 0, 0.006], rgba=dark, density=0, **col)  # fmt: skip
        mount.add_geom(name="bracket", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.06, 0.025, 0.012],
                       pos=[-0.03, 0, 0.018], rgba=dark, density=0, **col)  # fmt: skip
        mount.add_geom(name="forearm_stub", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.028, 0.025, 0],
                       pos=[-0.1, 0, _WRIST_POS[2]], quat=_quat([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
                       rgba=[0.75, 0.75, 0.78, 1], density=0, **vis)  # fmt: skip
        mount.add_site(
            name="tcp", pos=list(self.tcp_pos), size=[0.004, 0.004, 0.004], rgba=[1, 0.2, 0.2, 1], group=5
        )

        for g in spec.geoms:
            if (g.contype, g.conaffinity) == (0, 0):
                continue
            tiny = g.type == mujoco.mjtGeom.mjGEOM_BOX and max(g.size) <= 0.001
            bits = vis if tiny else col
            g.contype, g.conaffinity = bits["contype"], bits["conaffinity"]
            # the stiffer contacts of the other MiGA grippers (MuJoCo's soft defaults let a
            # pressing palm sink several mm into an object)
            g.solref, g.solimp = list(CONTACT_SOLREF), list(CONTACT_SOLIMP)
        for a in spec.actuators:
            if a.name in ("robot0:A_WRJ1", "robot0:A_WRJ0"):
                a.gainprm[0], a.biasprm[1] = self.wrist_kp, -self.wrist_kp
        check_collision_bits(spec, "shadow_hand")
        return spec

    def bind(self, model: mujoco.MjModel, prefix: str) -> None:
        super().bind(model, prefix)
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in self.actuator_ids]
        expected = [prefix + "robot0:" + a for a in ACTUATORS]
        if names != expected:
            raise GripperError(f"shadow_hand: unexpected actuators {names}")

    def contact_geom_names(self):
        parts = [
            f"robot0:C_{f}{p}" for f in ("ff", "mf", "rf", "lf") for p in ("distal", "middle", "proximal")
        ]
        return (*parts, "robot0:C_thdistal", "robot0:C_thmiddle", "robot0:C_palm0")
