"""One home for the names of the gripper-identity contract (standard library only).

The dataset format (``miga_dataset``), the policy (``lerobot_gvla``) and the simulator
(``miga_envs``) all import these names from here, so a level, a batch key or an episode column is
spelt once.

Where a vocabulary lives
------------------------
A frame's gripper identity is three int64 ``(1,)`` features, ``observation.gripper.<level>``;
their values index into the vocabulary stored in the feature's own ``names`` in
``meta/info.json``::

    "observation.gripper.instance": {"dtype": "int64", "shape": [1],
                                     "names": {"vocabulary": ["franka_hand", "robotiq_2f85", ...]}}

LeRobot keeps ``names`` through every tool it has (merge compares it, edits copy it), so the
vocabulary travels with the indices by construction. The same holds for ``substep_index`` and
the sub-step vocabulary. :func:`vocabulary_names` / :func:`feature_vocabulary` read it back and
:func:`vocabulary_feature` writes it; nothing else should spell the layout.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from miga_taxonomy.registry import TaxonomyError

#: the three levels of the taxonomy, in the order every artifact lists them
GRIPPER_LEVELS: tuple[str, ...] = ("platform", "type", "instance")

#: batch / frame keys of the gripper identity (int64 ``(1,)`` indices)
OBS_GRIPPER_PREFIX = "observation.gripper."
GRIPPER_KEYS: dict[str, str] = {level: f"{OBS_GRIPPER_PREFIX}{level}" for level in GRIPPER_LEVELS}

#: frame key of the sub-step label (outside ``observation.``: a target, not a policy input)
SUBSTEP_KEY = "substep_index"

#: key inside a feature's ``names`` dict that holds the vocabulary, in index order
VOCABULARY_NAMES_KEY = "vocabulary"

#: the environment's observation key holding the gripper identity dict
ENV_GRIPPER_KEY = "gripper"

#: the benchmark's task categories, in the order of the paper's Table 2 columns (the simulator's
#: tasks, ``--env.task`` selectors, the benchmark protocol and the dataset schema all read this)
TASK_CATEGORIES: tuple[str, ...] = ("flat", "stacked", "constrained", "semantic")
#: the category of a task from outside the benchmark (an imported or tagged recording)
OTHER_CATEGORY = "other"

#: per-dimension names of the MiGA end-effector layouts: the 8-D state and the 7-D eef-delta action
#: (what a dataset records in its features' names and the simulator's ``state_names`` /
#: ``action_names`` report for ``action_layout="eef_delta"``)
EEF_STATE_NAMES: tuple[str, ...] = (
    "eef_pos_x",
    "eef_pos_y",
    "eef_pos_z",
    "eef_axis_angle_x",
    "eef_axis_angle_y",
    "eef_axis_angle_z",
    "gripper_state_0",
    "gripper_state_1",
)
EEF_DELTA_ACTION_NAMES: tuple[str, ...] = (
    "eef_delta_pos_x",
    "eef_delta_pos_y",
    "eef_delta_pos_z",
    "eef_delta_axis_angle_x",
    "eef_delta_axis_angle_y",
    "eef_delta_axis_angle_z",
    "gripper_command",
)

#: per-episode metadata: extra columns of LeRobot's episodes table
EPISODE_COLUMNS: dict[str, str] = {
    "platform": "miga/platform",
    "type": "miga/type",
    "instance": "miga/instance",
    "task_name": "miga/task_name",
    "category": "miga/category",
    "strategy": "miga/strategy",
    "success": "miga/success",
    "failure_mode": "miga/failure_mode",
    "origin": "miga/origin",
    "seed": "miga/seed",
    # the paper's "language per gripper-task pair": read only by the `language` baseline; the
    # LeRobot `task` of an episode states the objective alone, the same for every gripper
    "gripper_description": "miga/gripper_description",
}


class VocabularyLayoutError(TaxonomyError):
    """A feature whose ``names`` do not hold a vocabulary in the layout above."""


def vocabulary_feature(names: Sequence[str]) -> dict[str, Any]:
    """The ``meta/info.json`` entry of an index feature whose values index into ``names``."""
    names = [str(n) for n in names]
    if not names:
        raise VocabularyLayoutError("a vocabulary needs at least one name")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise VocabularyLayoutError(f"a vocabulary must not repeat names; repeated: {dup}")
    return {"dtype": "int64", "shape": (1,), "names": {VOCABULARY_NAMES_KEY: names}}


def vocabulary_names(feature: Mapping[str, Any] | None) -> list[str] | None:
    """The vocabulary stored in one feature entry's ``names``, or None when it holds none."""
    if not isinstance(feature, Mapping):
        return None
    names = feature.get("names")
    if not isinstance(names, Mapping):
        return None
    vocab = names.get(VOCABULARY_NAMES_KEY)
    if not isinstance(vocab, list | tuple) or not vocab or not all(isinstance(n, str) for n in vocab):
        return None
    return list(vocab)


def feature_vocabulary(features: Mapping[str, Any]) -> dict[str, list[str]] | None:
    """The gripper vocabulary (level -> names) declared by a dataset's features.

    None when the features carry no gripper identity at all; a :class:`VocabularyLayoutError`
    naming the feature when some level is present without a readable vocabulary (an identity
    whose indices cannot be read by name is never guessed).
    """
    present = [level for level in GRIPPER_LEVELS if GRIPPER_KEYS[level] in features]
    if not present:
        return None
    out: dict[str, list[str]] = {}
    for level in GRIPPER_LEVELS:
        key = GRIPPER_KEYS[level]
        if key not in features:
            raise VocabularyLayoutError(
                f"feature {key!r} is missing while {[GRIPPER_KEYS[lv] for lv in present]} exist; "
                "a gripper identity needs all three levels"
            )
        vocab = vocabulary_names(features[key])
        if vocab is None:
            raise VocabularyLayoutError(
                f"feature {key!r} has names {features[key].get('names')!r}, which hold no vocabulary; "
                f"expected {{{VOCABULARY_NAMES_KEY!r}: [<{level} names in index order>]}} "
                "(repair the dataset with `miga-repair`, or tag it with `miga-tag`)"
            )
        out[level] = vocab
    return out
