"""Scene assembly: floor, table, arm + gripper (``MjSpec`` attachment at the flange), the task's
bodies, two cameras and lights, compiled into one ``MjModel``.

World frame: ``z`` up, the arm base at the origin on a pedestal whose top is level with the table
top (``TABLE_TOP_Z``), the table in front of it along ``+x``. The front camera looks at the table
from the far side; the wrist camera sits on the gripper base, looking along the approach axis.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from miga_envs.collision import STATIC_CONAFFINITY, STATIC_CONTYPE, VISUAL_CONAFFINITY, VISUAL_CONTYPE
from miga_envs.contact import GripperContacts
from miga_envs.grippers.base import Gripper
from miga_envs.robots.base import FLANGE_SITE, Arm
from miga_envs.tasks.base import CONTACT_SOLIMP, CONTACT_SOLREF, SceneLayout, Task

TABLE_TOP_Z = 0.75
TABLE_CENTER = (0.55, 0.0)
TABLE_HALF = (0.45, 0.6)
TABLE_THICKNESS = 0.04
ROBOT_BASE = (0.0, 0.0, TABLE_TOP_Z)
SCENE_EXTENT = 2.0
DEPTH_NEAR, DEPTH_FAR = 0.01, 100.0  # metres: camera clip planes
ARM_PREFIX = "arm/"
GRIPPER_PREFIX = "gripper/"
CAMERAS = ("front", "wrist")
#: the front (third-view) camera: across the table, a little to the side, looking at the workspace
FRONT_CAMERA_POS = (1.35, 0.35, 1.4)
FRONT_CAMERA_TARGET = (0.42, 0.0, 0.86)
FRONT_FOVY = 50.0
#: the wrist camera sits on the gripper base, beside the gripper (base-frame +y, off the closing
#: axis), just outside the gripper's bounding box, looking along the approach axis (+z) at a point
#: past the tcp. A gripper may set ``wrist_camera_pos`` / ``wrist_camera_target`` (base frame).
WRIST_CAMERA_MIN_OFFSET = 0.07
WRIST_CAMERA_CLEARANCE = 0.015
WRIST_CAMERA_LOOK_PAST_TCP = 0.12
WRIST_FOVY = 75.0
#: the blind-gripper mode's wrist camera, the same for every gripper, in the flange frame (where the
#: gripper is mounted; +z the approach axis): beside the flange like the sighted camera of the
#: smaller grippers, looking at a point 24 cm out (past every tcp: 10-20 cm)
BLIND_WRIST_CAMERA_POS = (0.0, 0.07, 0.02)
BLIND_WRIST_CAMERA_TARGET = (0.0, 0.0, 0.24)
#: the blind mode's control point, the same for every gripper: on the flange's axis, 15 cm out (the
#: tools' tcps are 8-20 cm out). The arm is driven, homed and observed at this point instead of the
#: gripper's own tcp, so the arm's pose, the cameras and the state are the same for every gripper;
#: where the fingers or the cup actually are is what a policy has to know
BLIND_TCP_OFFSET = 0.15
BLIND_TCP_SITE = "blind_tcp"
#: the geom group the blind mode moves the gripper's geoms to: MuJoCo's renderer draws groups 0-2
#: by default, and the group enters no physics (collisions use contype / conaffinity)
HIDDEN_GEOM_GROUP = 5


def look_at_quat(
    pos: Sequence[float], target: Sequence[float], up: Sequence[float] = (0, 0, 1)
) -> np.ndarray:
    """Quaternion (wxyz) of a MuJoCo camera at ``pos`` looking at ``target`` (cameras look along -z)."""
    fwd = np.asarray(target, float) - np.asarray(pos, float)
    fwd /= np.linalg.norm(fwd)
    up = np.asarray(up, float)
    if abs(np.dot(fwd, up)) > 0.999:
        up = np.array([1.0, 0.0, 0.0]) if abs(fwd[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(fwd, up)
    x /= np.linalg.norm(x)
    y = np.cross(x, fwd)
    mat = np.stack([x, y, -fwd], axis=1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.flatten())
    return quat


@dataclass
class Scene:
    """A compiled scene and the handles the env, the controller and the tasks need."""

    model: mujoco.MjModel
    arm: Arm
    gripper: Gripper
    task: Task
    layout: SceneLayout
    camera_ids: dict[str, int]
    gripper_body_ids: np.ndarray
    gripper_geom_ids: np.ndarray
    #: corners of the gripper's collision geometry (open, at qpos0) in the tcp frame; the
    #: controller keeps them above the floor (the table top)
    gripper_keypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: the site the arm is driven, homed and observed at: the gripper's tcp, or in the blind mode
    #: the flange-frame point :data:`BLIND_TCP_OFFSET` out (-1: the tcp)
    control_site_id: int = -1
    #: :attr:`gripper_keypoints` in the control site's frame (what the controller's floor guard uses)
    control_keypoints: np.ndarray | None = None
    #: the control site's pose in the tcp frame (position (3,), rotation (3, 3)); both sites are
    #: fixed to the gripper base, so it is a constant (identity when the control site is the tcp)
    control_in_tcp: tuple[np.ndarray, np.ndarray] = field(default_factory=lambda: (np.zeros(3), np.eye(3)))
    build_seconds: float = 0.0
    stats: dict = field(default_factory=dict)

    @property
    def tcp_site_id(self) -> int:
        return self.gripper.tcp_site_id

    def __post_init__(self) -> None:
        if self.control_site_id < 0:
            self.control_site_id = self.gripper.tcp_site_id
        if self.control_keypoints is None:
            self.control_keypoints = self.gripper_keypoints
        #: the gripper-contact queries (what tasks ask: touches, squeezing force)
        self.contacts = GripperContacts(self.model, self.gripper_geom_ids)

    def gripper_touches(self, data: mujoco.MjData, body_id: int) -> bool:
        """Whether any geom of the gripper is in (active) contact with body ``body_id``."""
        return self.contacts.touches_body(data, body_id)


def _add_table(spec: mujoco.MjSpec) -> None:
    body = spec.worldbody.add_body(name="table", pos=[*TABLE_CENTER, TABLE_TOP_Z - TABLE_THICKNESS / 2])
    body.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[*TABLE_HALF, TABLE_THICKNESS / 2],
        rgba=[0.55, 0.42, 0.3, 1],
        contype=STATIC_CONTYPE,
        conaffinity=STATIC_CONAFFINITY,
        friction=[1.0, 0.005, 0.0001],
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )
    leg_h = TABLE_TOP_Z - TABLE_THICKNESS
    for sx in (-1, 1):
        for sy in (-1, 1):
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.025, 0.025, leg_h / 2],
                pos=[
                    sx * (TABLE_HALF[0] - 0.05),
                    sy * (TABLE_HALF[1] - 0.05),
                    -TABLE_THICKNESS / 2 - leg_h / 2,
                ],
                rgba=[0.35, 0.27, 0.2, 1],
                contype=VISUAL_CONTYPE,
                conaffinity=VISUAL_CONAFFINITY,
            )
    spec.worldbody.add_geom(
        name="pedestal",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.11, 0.11, TABLE_TOP_Z / 2],
        pos=[ROBOT_BASE[0] - 0.02, ROBOT_BASE[1], TABLE_TOP_Z / 2 - 0.0005],
        rgba=[0.3, 0.3, 0.33, 1],
        contype=VISUAL_CONTYPE,
        conaffinity=VISUAL_CONAFFINITY,
    )


def _setup_world(spec: mujoco.MjSpec, image_size: int, timestep: float) -> None:
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    vis = spec.visual
    vis.global_.offwidth = vis.global_.offheight = max(int(image_size), 64)
    vis.quality.offsamples = 0  # no MSAA: llvmpipe pays per sample
    vis.quality.shadowsize = 0  # no shadow maps: a 1024^2 map costs ~2.5x a frame on llvmpipe
    # a fixed extent makes the clip planes (and so the depth range) the same in every scene:
    # near 1 cm (close enough for the wrist camera), far 100 m
    spec.stat.extent = SCENE_EXTENT
    spec.stat.center = [0.4, 0.0, 0.8]
    vis.map.znear = DEPTH_NEAR / SCENE_EXTENT
    vis.map.zfar = DEPTH_FAR / SCENE_EXTENT
    vis.headlight.ambient = [0.35, 0.35, 0.35]
    vis.headlight.diffuse = [0.45, 0.45, 0.45]
    vis.headlight.specular = [0.1, 0.1, 0.1]
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.62, 0.72, 0.82],
        rgb2=[0.95, 0.96, 0.98],
        width=64,
        height=64,
    )
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.05],
        rgba=[0.78, 0.78, 0.76, 1],
        contype=STATIC_CONTYPE,
        conaffinity=STATIC_CONAFFINITY,
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )
    spec.worldbody.add_light(
        name="key",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[0.6, -0.6, 2.5],
        dir=[-0.1, 0.25, -1.0],
        diffuse=[0.55, 0.55, 0.55],
        specular=[0.15, 0.15, 0.15],
        castshadow=False,
    )


def wrist_camera_placement(gripper: Gripper, gripper_spec: mujoco.MjSpec) -> tuple[np.ndarray, np.ndarray]:
    """Wrist camera position and look-at target in the gripper base frame (see the constants)."""
    if gripper.wrist_camera_pos is not None and gripper.wrist_camera_target is not None:
        return np.asarray(gripper.wrist_camera_pos, float), np.asarray(gripper.wrist_camera_target, float)
    model = gripper_spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
    tcp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    Rb, pb = data.xmat[base].reshape(3, 3), data.xpos[base]
    z_tcp = float((Rb.T @ (data.site_xpos[tcp] - pb))[2])
    # widest rendered part between the flange and the tcp (palm / housing): the camera sits just
    # outside it in y, level with its distal face, so the palm does not fill the view
    y_max, z_top = 0.0, 0.0
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    for g in range(model.ngeom):
        if model.geom_group[g] > 2:  # not rendered
            continue
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        world = (corners * h + c) @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        local = (world - pb) @ Rb
        if local[:, 2].min() > z_tcp - 0.02:  # fingertips: keep them in view
            continue
        y = float(np.abs(local[:, 1]).max())
        if y > y_max:
            y_max, z_top = y, float(local[:, 2].max())
    y_cam = max(WRIST_CAMERA_MIN_OFFSET, y_max + WRIST_CAMERA_CLEARANCE)
    z_cam = float(np.clip(z_top, 0.02, max(0.02, z_tcp - 0.04)))
    return np.array([0.0, y_cam, z_cam]), np.array([0.0, 0.0, z_tcp + WRIST_CAMERA_LOOK_PAST_TCP])


def site_in_frame_of(model: mujoco.MjModel, site: int, frame_site: int) -> tuple[np.ndarray, np.ndarray]:
    """Pose (position, rotation) of ``site`` in the frame of ``frame_site``, at ``qpos0``."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rf = data.site_xmat[frame_site].reshape(3, 3)
    return rf.T @ (data.site_xpos[site] - data.site_xpos[frame_site]), rf.T @ data.site_xmat[site].reshape(
        3, 3
    )


def gripper_keypoints(model: mujoco.MjModel, geom_ids: np.ndarray, tcp_site: int) -> np.ndarray:
    """Bounding-box corners of the collidable gripper geoms in the tcp frame (at ``qpos0``)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    Rt, pt = data.site_xmat[tcp_site].reshape(3, 3), data.site_xpos[tcp_site]
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    pts = []
    for g in geom_ids:
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        world = (corners * h + c) @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        pts.append((world - pt) @ Rt)
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def _subtree_bodies(model: mujoco.MjModel, root: int) -> np.ndarray:
    ids = [root]
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in ids:
            ids.append(b)
    return np.array(ids, dtype=int)


def _flange_pose_in_base(gripper_spec: mujoco.MjSpec) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and position that take flange-frame points into the gripper's base frame.

    The gripper's ``base`` body is placed relative to the flange site it is attached at (identity
    for every gripper here, but a model may offset its base)."""
    base = gripper_spec.body("base")
    quat = np.asarray(base.quat, float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat / np.linalg.norm(quat))
    rot = rot.reshape(3, 3)
    return rot.T, -rot.T @ np.asarray(base.pos, float)


def blind_wrist_camera_placement(gripper_spec: mujoco.MjSpec) -> tuple[np.ndarray, np.ndarray]:
    """The blind mode's wrist camera (position, look-at target) in the gripper base frame: one pose
    in the flange frame for every gripper, so the camera's viewpoint does not tell the gripper."""
    rot, offset = _flange_pose_in_base(gripper_spec)
    pos = rot @ np.asarray(BLIND_WRIST_CAMERA_POS, float) + offset
    target = rot @ np.asarray(BLIND_WRIST_CAMERA_TARGET, float) + offset
    return pos, target


def build_scene(
    arm: Arm,
    gripper: Gripper,
    task: Task,
    image_size: int = 128,
    timestep: float = 0.002,
    hide_gripper: bool = False,
) -> Scene:
    """Assemble and compile the scene; binds the arm, the gripper and the task.

    ``hide_gripper``: the blind-gripper mode (rendering only, physics unchanged): the gripper's geoms
    are not drawn by any camera and the wrist camera takes one flange-frame pose for every gripper.
    """
    t0 = time.perf_counter()
    spec = mujoco.MjSpec()
    spec.modelname = f"miga_{task.name}_{arm.name}_{gripper.name}"
    spec.compiler.degree = False
    _setup_world(spec, image_size, timestep)
    _add_table(spec)

    # arm at the robot base, gripper at the arm's flange site
    mount = spec.worldbody.add_frame(pos=[b + o for b, o in zip(ROBOT_BASE, arm.mount_offset, strict=True)])
    spec.attach(arm.build_spec(), prefix=ARM_PREFIX, frame=mount)
    flange = spec.site(ARM_PREFIX + FLANGE_SITE)
    if flange is None:
        raise RuntimeError(f"arm {arm.name!r} has no {FLANGE_SITE!r} site")
    gripper_spec = gripper.build_spec()
    if gripper_spec.body("base") is None or gripper_spec.site("tcp") is None:
        raise RuntimeError(f"gripper {gripper.name!r}: its spec needs a body 'base' and a site 'tcp'")
    if hide_gripper:
        wpos, wtarget = blind_wrist_camera_placement(gripper.build_spec())
        rot, offset = _flange_pose_in_base(gripper_spec)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.flatten())  # the site's axes are the flange's
        gripper_spec.body("base").add_site(
            name=BLIND_TCP_SITE,
            pos=list(rot @ np.array([0.0, 0.0, BLIND_TCP_OFFSET]) + offset),
            quat=list(quat),
        )
    else:
        wpos, wtarget = wrist_camera_placement(gripper, gripper.build_spec())
    spec.attach(gripper_spec, prefix=GRIPPER_PREFIX, site=flange)

    # gravity compensation of arm and gripper (like the real controllers' payload compensation),
    # so the position servos track without a gravity sag
    for body in spec.bodies:
        if body.name.startswith((ARM_PREFIX, GRIPPER_PREFIX)):
            body.gravcomp = 1.0

    # cameras
    spec.worldbody.add_camera(
        name="front",
        pos=list(FRONT_CAMERA_POS),
        quat=list(look_at_quat(FRONT_CAMERA_POS, FRONT_CAMERA_TARGET)),
        fovy=FRONT_FOVY,
    )
    spec.body(GRIPPER_PREFIX + "base").add_camera(
        name="wrist", pos=list(wpos), quat=list(look_at_quat(wpos, wtarget, up=(0, 1, 0))), fovy=WRIST_FOVY
    )

    layout = SceneLayout(
        table_top_z=TABLE_TOP_Z,
        table_center=TABLE_CENTER,
        table_half_size=TABLE_HALF,
        robot_base=tuple(b + o for b, o in zip(ROBOT_BASE, arm.mount_offset, strict=True)),
        platform=arm.name,
        gripper=gripper.name,
        gripper_type=gripper.type,
    )
    task.build(spec, layout)
    model = spec.compile()

    arm.bind(model, ARM_PREFIX)
    gripper.bind(model, GRIPPER_PREFIX)
    if gripper.tcp_site_id < 0 or gripper.base_body_id < 0:
        raise RuntimeError(f"gripper {gripper.name!r}: 'tcp' site or 'base' body not found after compile")
    gbodies = _subtree_bodies(model, gripper.base_body_id)
    ggeoms = np.flatnonzero(np.isin(model.geom_bodyid, gbodies))
    if hide_gripper:
        model.geom_group[ggeoms] = HIDDEN_GEOM_GROUP
    cams = {c: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, c) for c in CAMERAS}
    control = gripper.tcp_site_id
    if hide_gripper:
        control = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, GRIPPER_PREFIX + BLIND_TCP_SITE)
    scene = Scene(
        model=model,
        arm=arm,
        gripper=gripper,
        task=task,
        layout=layout,
        camera_ids=cams,
        gripper_body_ids=gbodies,
        gripper_geom_ids=ggeoms,
        gripper_keypoints=gripper_keypoints(model, ggeoms, gripper.tcp_site_id),
        control_site_id=control,
        control_keypoints=gripper_keypoints(model, ggeoms, control),
        control_in_tcp=site_in_frame_of(model, control, gripper.tcp_site_id),
    )
    task.bind(model, scene)
    scene.build_seconds = time.perf_counter() - t0
    scene.stats = {
        "bodies": model.nbody,
        "geoms": model.ngeom,
        "actuators": model.nu,
        "arm_dof": arm.dof,
        "gripper_actuators": len(gripper.actuator_ids),
        "gripper_bodies": len(gbodies),
        "nq": model.nq,
    }
    return scene
