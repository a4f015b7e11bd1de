"""Gripper classes register themselves: a user's gripper (a taxonomy entry through
``MIGA_TAXONOMY_PATH`` plus a ``Gripper`` subclass in their own module, named by
``MIGA_GRIPPER_MODULES`` or imported first) builds, runs in an env with real MuJoCo physics and
runs a task's expert; duplicate names, abstract bases and unknown names behave as documented."""

from __future__ import annotations

import itertools
import sys
import textwrap

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from envs_testlib import make_env

import miga_envs  # noqa: F401  (registers the tasks)
from miga_envs.grippers import (
    GRIPPERS,
    MODULES_ENV_VAR,
    FrankaHand,
    Gripper,
    GripperError,
    ServoGripper,
    SuctionCup,
    make_gripper,
    registry,
)
from miga_envs.rollout import run_expert_episode
from miga_taxonomy import TaxonomyError, default_taxonomy

#: a user's module, written to tmp_path: a procedural two-finger slide jaw (NAME is replaced)
USER_MODULE = '''
"""A user's gripper, defined outside the package: a two-finger slide jaw built procedurally."""

import mujoco

from miga_envs.grippers import (
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    PROVISIONAL_GRASP,
    ServoGripper,
    check_collision_bits,
)

BOX = mujoco.mjtGeom.mjGEOM_BOX


class SlideJaw(ServoGripper):
    """Two fingers on slide joints (an equality keeps them symmetric), one position servo."""

    name = "NAME"
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.02)
    ctrl_open, ctrl_closed = (0.0,), (0.03,)
    opening_joints = (("left", 0.0, 0.03), ("right", 0.0, 0.03))

    def build_spec(self):
        spec = mujoco.MjSpec()
        bits = {"contype": GRIPPER_CONTYPE, "conaffinity": GRIPPER_CONAFFINITY}
        base = spec.worldbody.add_body(name="base")
        base.add_geom(name="housing", type=BOX, size=[0.045, 0.02, 0.02], pos=[0, 0, 0.02], mass=0.3, **bits)
        base.add_site(name="tcp", pos=[0, 0, 0.09])
        for side, sign in (("left", -1.0), ("right", 1.0)):
            finger = base.add_body(name=side + "_finger", pos=[sign * 0.04, 0, 0.07])
            finger.add_joint(
                name=side, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[-sign, 0, 0], range=[0, 0.03],
                damping=20.0, armature=0.01,
            )
            finger.add_geom(name=side + "_pad", type=BOX, size=[0.005, 0.01, 0.03], mass=0.1, **bits)
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT, name1="right", name2="left", objtype=mujoco.mjtObj.mjOBJ_JOINT
        )
        act = spec.add_actuator(name="close", target="left", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=1000.0)
        act.ctrlrange = [0.0, 0.03]
        act.forcerange = [-40.0, 40.0]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        check_collision_bits(spec, self.name)
        return spec

    def contact_geom_names(self):
        return ("left_pad", "right_pad")
'''

#: its taxonomy entry (the bodies above weigh 0.5 kg)
USER_ENTRY = """
[gripper_instance.NAME]
type = "parallel_jaw"
finger_count = 2
dof = 1
max_aperture_m = 0.06
mass_kg = 0.5
max_force_n = 40.0
contact = "friction"
"""

_UNIQUE = itertools.count()
_MODULE_PREFIX = "miga_test_user_gripper_"


@pytest.fixture(autouse=True)
def restore_registry():
    """Every gripper a test registers is gone afterwards (the package's own tests require the
    registry to equal the default taxonomy), and so are the user modules it imported."""
    saved = dict(registry._CLASSES)
    yield
    registry._CLASSES.clear()
    registry._CLASSES.update(saved)
    for module in [m for m in sys.modules if m.startswith(_MODULE_PREFIX)]:
        del sys.modules[module]


def _taxonomy(tmp_path, monkeypatch, *names: str) -> None:
    """A user taxonomy file with one slide-jaw entry per name, named by MIGA_TAXONOMY_PATH."""
    path = tmp_path / f"my_grippers_{next(_UNIQUE)}.toml"
    path.write_text("".join(USER_ENTRY.replace("NAME", n) for n in names))
    monkeypatch.setenv("MIGA_TAXONOMY_PATH", str(path))


@pytest.fixture
def user_gripper(tmp_path, monkeypatch) -> str:
    """A user's gripper as the docs describe it: their TOML, their module, two env vars. Nothing is
    imported here: the first registry lookup imports the module. Returns the instance name."""
    k = next(_UNIQUE)
    name, module = f"test_slide_jaw_{k}", f"{_MODULE_PREFIX}{k}"
    (tmp_path / f"{module}.py").write_text(textwrap.dedent(USER_MODULE).replace("NAME", name))
    monkeypatch.syspath_prepend(str(tmp_path))
    _taxonomy(tmp_path, monkeypatch, name)
    monkeypatch.setenv(MODULES_ENV_VAR, module)
    assert module not in sys.modules and name not in registry._CLASSES
    return name


def test_user_gripper_registers_from_its_module(user_gripper):
    g = make_gripper(user_gripper)
    cls = type(g)
    assert cls.__name__ == "SlideJaw" and cls.__module__.startswith(_MODULE_PREFIX)
    assert GRIPPERS[user_gripper] is cls and user_gripper in GRIPPERS
    # iteration: the taxonomy's order, the user's entry last
    assert list(GRIPPERS) == list(default_taxonomy().instance_names)
    assert g.type == "parallel_jaw" and g.dof == 1 == default_taxonomy().instance(user_gripper).dof
    model = g.build_spec().compile()
    g.bind(model, "")
    assert g.mass() == pytest.approx(default_taxonomy().instance(user_gripper).mass_kg)


def test_user_gripper_env_resets_and_steps(user_gripper):
    """Made by name through gymnasium: its geoms are in the compiled scene, closing moves its
    slide joints to the closed target and the gripper state in agent_pos follows; opening returns."""
    env = gym.make("miga/Minimal-v0", platform="franka_panda", gripper=user_gripper, obs_type="state")
    try:
        obs, _ = env.reset(seed=0)
        u = env.unwrapped
        g, m = u.gripper, u.model
        assert type(g).__name__ == "SlideJaw" and u.gripper_name == user_gripper
        geoms = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) for i in g.geom_ids}
        assert geoms == {g.prefix + n for n in ("housing", "left_pad", "right_pad")}
        joints = [
            m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, g.prefix + s)]
            for s in ("left", "right")
        ]
        assert np.allclose(u.data.qpos[joints], 0.0, atol=1e-6)
        assert obs["agent_pos"][-2:] == pytest.approx([1.0, 0.0], abs=1e-3)  # open, no effort
        assert int(obs["gripper"]["instance"][0]) == default_taxonomy().instance_index(user_gripper)
        action = np.zeros(7, np.float32)
        action[6] = 1.0  # close
        for _ in range(10):
            obs, *_ = env.step(action)
        assert np.allclose(u.data.qpos[joints], 0.03, atol=1e-3)
        assert obs["agent_pos"][-2] < 0.05  # the opening reading follows the joints
        action[6] = -1.0  # open
        for _ in range(10):
            obs, *_ = env.step(action)
        assert np.allclose(u.data.qpos[joints], 0.0, atol=1e-3)
        assert obs["agent_pos"][-2] > 0.95
    finally:
        env.close()


def test_user_gripper_runs_a_task_expert(user_gripper):
    """Its type (parallel_jaw) has FlatCan strategies: the default one picks the can."""
    env = gym.make("miga/FlatCan-v0", platform="franka_panda", gripper=user_gripper, obs_type="state")
    try:
        ep = run_expert_episode(env, seed=3)
    finally:
        env.close()
    assert ep.strategy == "pinch_across"
    assert ep.success, ep.info


def test_class_defined_in_process_runs_like_the_model_it_copies(tmp_path, monkeypatch):
    """The other way in: define (import) the class before making the env. A FrankaHand subclass
    under its own name runs the FlatCan expert exactly as the Franka Hand does."""
    name = f"test_twin_hand_{next(_UNIQUE)}"
    (tmp_path / "twin.toml").write_text(
        f"[gripper_instance.{name}]\ntype = 'parallel_jaw'\nfinger_count = 2\ndof = 1\n"
        "max_aperture_m = 0.08\nmass_kg = 0.73\nmax_force_n = 70.0\ncontact = 'friction'\n"
    )
    monkeypatch.setenv("MIGA_TAXONOMY_PATH", str(tmp_path / "twin.toml"))
    twin = type("TwinHand", (FrankaHand,), {"name": name, "__module__": __name__})
    assert GRIPPERS[name] is twin and GRIPPERS["franka_hand"] is FrankaHand
    episodes = []
    for g in ("franka_hand", name):
        env = gym.make("miga/FlatCan-v0", platform="franka_panda", gripper=g, obs_type="state")
        try:
            episodes.append(run_expert_episode(env, seed=3, observations=True))
        finally:
            env.close()
    ref, mine = episodes
    assert ref.success and mine.success and ref.steps == mine.steps
    for a, b in zip(ref.observations, mine.observations, strict=True):
        assert np.array_equal(a["agent_pos"], b["agent_pos"])
        assert np.array_equal(a["environment_state"], b["environment_state"])
    assert int(mine.observations[0]["gripper"]["instance"][0]) == default_taxonomy().instance_index(name)


class _Jaw(ServoGripper):
    """A complete gripper without a ``name``: a base for the classes below (it does not register)."""

    ctrl_open, ctrl_closed = (0.0,), (1.0,)

    def build_spec(self) -> mujoco.MjSpec:
        raise NotImplementedError

    def contact_geom_names(self):
        return ()


def test_intermediate_bases_and_unnamed_variants_do_not_register():
    registered = set(registry._CLASSES.values())
    assert not registered & {Gripper, ServoGripper, SuctionCup, _Jaw}
    assert all("name" in vars(cls) for cls in registered)

    class SlowerFrankaHand(FrankaHand):  # a variant: no name of its own
        actuation_time = 0.9

    assert set(registry._CLASSES.values()) == registered
    assert GRIPPERS["franka_hand"] is FrankaHand
    env = make_env(gripper="franka_hand")  # the env takes a variant as a Gripper object instead
    env.close()
    from miga_envs.env import MigaEnv

    env = MigaEnv(platform="franka_panda", gripper=SlowerFrankaHand(), obs_type="state")
    try:
        assert type(env.gripper) is SlowerFrankaHand
    finally:
        env.close()


def test_duplicate_name_names_both_classes():
    class First(_Jaw):
        name = "test_duplicate"

    with pytest.raises(GripperError) as err:

        class Second(_Jaw):
            name = "test_duplicate"

    msg = str(err.value)
    assert "'test_duplicate' is registered twice" in msg
    assert f"{__name__}.{First.__qualname__}" in msg and "<locals>.Second" in msg
    assert GRIPPERS["test_duplicate"] is First

    with pytest.raises(
        GripperError,
        match=r"'franka_hand' is registered twice: by miga_envs\.grippers\.parallel\.FrankaHand and by .*Impostor",
    ):

        class Impostor(_Jaw):
            name = "franka_hand"

    assert GRIPPERS["franka_hand"] is FrankaHand


def test_redefining_the_same_class_replaces_it():
    """A module imported again (a reload) defines its classes again: not a duplicate."""

    def define():
        class Reloaded(_Jaw):
            name = "test_reloaded"

        return Reloaded

    old, new = define(), define()
    assert old is not new and GRIPPERS["test_reloaded"] is new


def test_named_class_must_be_complete():
    with pytest.raises(
        GripperError, match=r"sets name 'test_half' but does not implement build_spec, contact_geom_names"
    ):

        class Half(ServoGripper):
            name = "test_half"

    assert "test_half" not in GRIPPERS
    with pytest.raises(GripperError, match="`name` must be a non-empty instance name"):

        class Nameless(_Jaw):
            name = ""


def test_unknown_name_lists_the_models():
    with pytest.raises(TaxonomyError) as err:
        make_gripper("bad")
    assert (
        str(err.value)
        == f"unknown gripper instance 'bad'; known gripper instances: {', '.join(sorted(GRIPPERS))}"
    )


def test_default_taxonomy_every_instance_has_a_model():
    assert list(GRIPPERS) == list(default_taxonomy().instance_names)
    for name, cls in GRIPPERS.items():
        assert vars(cls)["name"] == name and isinstance(make_gripper(name), cls)


def test_taxonomy_instance_without_model_is_refused(tmp_path, monkeypatch):
    name = f"test_modelless_{next(_UNIQUE)}"
    _taxonomy(tmp_path, monkeypatch, name)
    with pytest.raises(TaxonomyError) as err:
        make_gripper(name)
    msg = str(err.value)
    assert msg.startswith(f"gripper instance {name!r} is in the taxonomy but has no gripper model; ")
    assert all(n in msg for n in GRIPPERS) and MODULES_ENV_VAR in msg
    with pytest.raises(TaxonomyError, match="has no gripper model"):
        gym.make("miga/Minimal-v0", platform="franka_panda", gripper=name, obs_type="state")


def test_model_without_taxonomy_entry_is_refused():
    class Untaxed(_Jaw):
        name = "test_untaxed"

    with pytest.raises(
        TaxonomyError,
        match=r"Untaxed has name 'test_untaxed', which is not a gripper instance.*MIGA_TAXONOMY_PATH",
    ):
        make_gripper("test_untaxed")


def test_bad_gripper_module_is_one_clear_error(monkeypatch):
    monkeypatch.setenv(MODULES_ENV_VAR, "miga_no_such_gripper_module")
    with pytest.raises(TaxonomyError) as err:
        make_gripper("franka_hand")
    msg = str(err.value)
    assert msg.startswith(f"{MODULES_ENV_VAR}=miga_no_such_gripper_module: cannot import gripper module")
    assert "ModuleNotFoundError" in msg and "\n" not in msg
    with pytest.raises(TaxonomyError, match=MODULES_ENV_VAR):
        "franka_hand" in GRIPPERS  # noqa: B015


def test_registry_view_is_read_only():
    with pytest.raises(TypeError):
        GRIPPERS["test_x"] = FrankaHand  # type: ignore[index]
    with pytest.raises((TypeError, AttributeError)):
        del GRIPPERS["franka_hand"]  # type: ignore[attr-defined]
    assert "franka_hand" in GRIPPERS
