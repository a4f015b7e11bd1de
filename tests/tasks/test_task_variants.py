"""Object variants: ``gym.make("miga/<Task>-v0", variant="novel")`` swaps in zero-shot objects.

``train`` (the default) is today's scene, unchanged; ``novel`` gives every benchmark task new
objects (size, mass, colour, friction) that its experts still handle.
"""

import gymnasium as gym
import numpy as np
import pytest
from tasks_testlib import ONE_PER_TYPE, make_env, run_expert

import miga_envs
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask

BENCHMARK = [t["name"] for t in miga_envs.list_tasks(benchmark_only=True)]

#: today's training objects after ``reset(seed=0)`` (pure draws of the seeded generator, no
#: physics): sums over every task object of geom sizes, body masses, geom colours, geom frictions
TRAIN_SEED0 = {
    "WallSlot": (0.137779, 0.190995, 2.55, 1.0051),
    "NarrowBin": (0.100447, 0.164929, 2.2, 1.0051),
    "LowShelf": (0.081663, 0.18213, 2.1, 1.0051),
    "FlatCase": (0.1848, 0.101322, 2.2, 0.8051),
    "FlatBall": (0.088768, 0.083489, 9.6, 4.0208),
    "FlatCan": (0.096595, 0.158195, 1.97, 1.007),
    "UprightCup": (0.134798, 0.336913, 8.099999, 3.0153),
    "ToolHandle": (0.204493, 0.422006, 4.66, 2.0102),
    "FragileBox": (0.138296, 0.376398, 5.78, 2.0102),
    "StackTop": (0.375792, 1.192209, 6.6, 3.0153),
    "StackedBooks": (0.577804, 0.913507, 7.2, 2.3153),
    "CoveredBox": (0.256873, 0.245097, 5.05, 1.6102),
    "FlatSponge": (0.109065, 0.020496, 2.95, 1.2051),
    "FlatRemote": (0.122261, 0.101322, 1.38, 0.9051),
    "FlatTin": (0.062353, 0.156146, 2.2, 0.8051),
    "FlatBoard": (0.2073, 0.252479, 2.76, 0.9051),
    "FlatBottle": (0.126958, 0.258195, 2.15, 1.0051),
    "FlatSoap": (0.089524, 0.090992, 3.47, 0.3051),
    "CupHolder": (0.090742, 0.332551, 1.95, 1.0051),
    "FoamInsert": (0.08897, 0.152796, 2.5, 1.0051),
    "BoardStand": (0.145634, 0.259424, 2.85, 1.0051),
    "EggCup": (0.03105, 0.080664, 2.9, 1.0055),
    "BottleRack": (0.158199, 0.382551, 1.75, 1.007),
    "BallChannel": (0.03105, 0.080664, 2.9, 1.0055),
    "HotPan": (0.184218, 0.253064, 3.83, 2.0102),
    "RipeFruit": (0.082205, 0.230826, 6.5, 3.0165),
    "WetPaintBox": (0.118669, 0.148531, 4.77, 2.0102),
    "LooseLidJar": (0.115557, 0.307386, 4.95, 2.0102),
    "PaintBucket": (0.264466, 0.359424, 8.46, 4.0204),
    "KitchenKnife": (0.164249, 0.139574, 4.84, 2.0102),
    "StackedCans": (0.176198, 0.425062, 5.32, 1.9102),
    "BallOnGlass": (0.641178, 0.248863, 51.349998, 14.0714),
    "PizzaBoxOnBox": (0.502141, 0.686913, 5.35, 1.5102),
    "RodAcrossBlocks": (0.416298, 0.65302, 7.3, 2.8153),
    "PotLid": (0.29544, 1.571327, 6.28, 2.8153),
    "StackedPlates": (0.354705, 1.140995, 10.93, 2.3153),
}
#: per task, a gripper and a seed whose expert episode on the novel objects succeeds
#: (``bench/bench_expert_success.py --variant novel --platforms franka_panda --episodes 5``)
NOVEL_EXPERT = {
    "FlatCase": ("ur10_suction_cup", 0),
    "FlatBall": ("franka_hand", 0),
    "FlatCan": ("franka_hand", 0),
    "StackTop": ("franka_hand", 0),
    "StackedBooks": ("ur10_suction_cup", 0),
    "CoveredBox": ("ur10_suction_cup", 0),
    "WallSlot": ("ur10_suction_cup", 0),
    "NarrowBin": ("franka_hand", 1),
    "LowShelf": ("franka_hand", 0),
    "UprightCup": ("soft_2f", 0),
    "ToolHandle": ("franka_hand", 0),
    "FragileBox": ("soft_2f", 0),
    "FlatSponge": ("franka_hand", 0),
    "FlatRemote": ("franka_hand", 0),
    "FlatTin": ("robotiq_3f", 0),
    "FlatBoard": ("franka_hand", 0),
    "FlatBottle": ("franka_hand", 0),
    "FlatSoap": ("franka_hand", 0),
    "CupHolder": ("franka_hand", 0),
    "FoamInsert": ("franka_hand", 0),
    "BoardStand": ("franka_hand", 0),
    "EggCup": ("franka_hand", 0),
    "BottleRack": ("franka_hand", 0),
    "BallChannel": ("franka_hand", 0),
    "HotPan": ("franka_hand", 0),
    "RipeFruit": ("robotiq_3f", 0),
    "WetPaintBox": ("franka_hand", 0),
    "LooseLidJar": ("franka_hand", 0),
    "PaintBucket": ("franka_hand", 0),
    "KitchenKnife": ("franka_hand", 0),
    "StackedCans": ("franka_hand", 0),
    "BallOnGlass": ("franka_hand", 0),
    "PizzaBoxOnBox": ("ur10_suction_cup", 0),
    "RodAcrossBlocks": ("franka_hand", 0),
    "PotLid": ("franka_hand", 0),
    "StackedPlates": ("ur10_suction_cup", 0),
}


def _gripper_for(task: str) -> str:
    types = miga_envs.get_task_class(task).supported_gripper_types()
    return ONE_PER_TYPE["parallel_jaw" if "parallel_jaw" in types else types[0]]


def _objects(env) -> dict[str, np.ndarray]:
    """The task objects' size, mass, colour and friction in the compiled model."""
    u = env.unwrapped
    m, objs = u.model, u.task_def.objects.values()
    geoms = np.concatenate([o.geom_ids for o in objs])
    return {
        "size": m.geom_size[geoms].copy(),
        "mass": m.body_mass[[o.body_id for o in objs]].copy(),
        "rgba": m.geom_rgba[geoms].copy(),
        "friction": m.geom_friction[geoms].copy(),
    }


def test_every_benchmark_task_lists_train_and_novel():
    assert len(BENCHMARK) == 36 and set(BENCHMARK) == set(TRAIN_SEED0) == set(NOVEL_EXPERT)
    listed = {t["name"]: t for t in miga_envs.list_tasks()}
    variants = miga_envs.list_variants()
    for name in BENCHMARK:
        assert listed[name]["variants"] == ["train", "novel"]
        assert set(variants[name]) == {"train", "novel"}
        assert all(variants[name].values()), f"{name}: every variant is described"
        assert variants[name]["train"] != variants[name]["novel"]
    # the development scene has only its one object
    assert listed["Minimal"]["variants"] == ["train"]
    assert miga_envs.list_variants("FlatCase") == {"FlatCase": variants["FlatCase"]}
    with pytest.raises(ValueError, match="unknown task 'Nope'.*FlatCase"):
        miga_envs.list_variants("Nope")


@pytest.mark.parametrize("task", BENCHMARK)
def test_novel_objects_differ_in_size_mass_colour_and_friction(task):
    g = _gripper_for(task)
    train, novel = make_env(task, g), make_env(task, g, variant="novel")
    try:
        assert train.variant == "train" and novel.variant == "novel"
        assert novel.task_def.variant == "novel"
        for seed in (0, 1):
            train.reset(seed=seed)
            novel.reset(seed=seed)
            a, b = _objects(train), _objects(novel)
            for attr in ("size", "mass", "rgba", "friction"):
                assert not np.allclose(a[attr], b[attr]), f"{task}: novel objects have the train {attr}"
        # every overridden parameter really differs from the training value
        cls = type(novel.task_def)
        for key, value in cls.variants["novel"].items():
            assert value != getattr(cls, key), f"{task}: novel {key} equals train"
            assert getattr(novel.task_def, key) == value and getattr(train.task_def, key) == getattr(cls, key)
    finally:
        train.close()
        novel.close()


@pytest.mark.parametrize("task", BENCHMARK)
def test_train_is_todays_scene(task):
    g = _gripper_for(task)
    default, train = make_env(task, g), make_env(task, g, variant="train")
    try:
        assert default.variant == "train"
        d_obs, _ = default.reset(seed=0)
        t_obs, _ = train.reset(seed=0)
        np.testing.assert_array_equal(d_obs["environment_state"], t_obs["environment_state"])
        got = _objects(default)
        sums = tuple(float(got[k].sum()) for k in ("size", "mass", "rgba", "friction"))
        np.testing.assert_allclose(
            sums, TRAIN_SEED0[task], atol=2e-6, err_msg=f"{task}: train objects changed"
        )
    finally:
        default.close()
        train.close()


def test_unknown_variant_is_a_clear_error_before_building():
    with pytest.raises(
        ValueError, match="task 'FlatCan' has no object variant 'unseen'; valid variants: train, novel"
    ):
        gym.make("miga/FlatCan-v0", variant="unseen", obs_type="state")
    with pytest.raises(
        ValueError, match="task 'Minimal' has no object variant 'novel'; valid variants: train$"
    ):
        gym.make("miga/Minimal-v0", variant="novel", obs_type="state")
    with pytest.raises(ValueError, match="not inside `task_kwargs`"):
        make_env("FlatCan", task_kwargs={"variant": "novel"})


def test_a_malformed_variant_table_is_refused_at_registration():
    class BadVariant(LiftHoldTask):
        name = "BadVariantProbe"
        MASS = (0.1, 0.2)
        variants = {"novel": {"MAS": (0.2, 0.3)}}

    with pytest.raises(ValueError, match=r"variant 'novel' overrides \['MAS'\]"):
        register_task(BadVariant)

    class TrainListed(LiftHoldTask):
        name = "TrainListedProbe"
        variants = {"train": {}}

    with pytest.raises(ValueError, match="'train' is the implicit variant"):
        register_task(TrainListed)
    assert "BadVariantProbe" not in {t["name"] for t in miga_envs.list_tasks()}


@pytest.mark.parametrize("task", BENCHMARK)
def test_expert_succeeds_on_the_novel_objects(task):
    # Contact-rich rollouts can tip one seed either way on another CPU's floating point (seen:
    # BottleRack seed 0 held 4 of 10 steps on one machine, passed on another). So the claim is "the
    # expert succeeds on at least 2 of 3 seeds": when the listed seed fails, the next two must pass.
    gripper, seed = NOVEL_EXPERT[task]
    env = make_env(task, gripper, variant="novel")
    try:
        success, info, _ = run_expert(env, seed)
        if not success:
            for retry in (seed + 1, seed + 2):
                ok, info, _ = run_expert(env, retry)
                assert ok, (
                    f"{task} novel, {gripper}: expert failed on seed {seed} and seed {retry}, last info {info}"
                )
    finally:
        env.close()


def test_novel_episodes_are_deterministic():
    a, b = make_env("ToolHandle", variant="novel"), make_env("ToolHandle", variant="novel")
    try:
        s1, _ = a.reset(seed=5)
        s2, _ = b.reset(seed=5)
        np.testing.assert_array_equal(s1["environment_state"], s2["environment_state"])
        for _ in range(5):
            o1, *_ = a.step(np.full(7, 0.1))
            o2, *_ = b.step(np.full(7, 0.1))
        np.testing.assert_array_equal(o1["environment_state"], o2["environment_state"])
        other, _ = a.reset(seed=6)
        assert not np.array_equal(other["environment_state"], s1["environment_state"])
    finally:
        a.close()
        b.close()
