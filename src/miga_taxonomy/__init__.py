"""The MiGA gripper taxonomy: platforms, gripper types and gripper instances.

The taxonomy is data (``taxonomy.toml`` beside this module), not code. Names are canonical; the
indices a :class:`Taxonomy` hands out are local to it, so every artifact (dataset, checkpoint)
stores its vocabulary by name and maps through :func:`index_map` when it meets another one.

:mod:`miga_taxonomy.keys` is the one home of the identity contract's names (levels, batch keys,
episode columns) and of the layout that stores a vocabulary in a feature's ``names``.

This package depends on the standard library only, so the dataset format, the policy and the
simulator can all share it.
"""

from miga_taxonomy.keys import (
    EEF_DELTA_ACTION_NAMES,
    EEF_STATE_NAMES,
    ENV_GRIPPER_KEY,
    EPISODE_COLUMNS,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    OBS_GRIPPER_PREFIX,
    OTHER_CATEGORY,
    SUBSTEP_KEY,
    TASK_CATEGORIES,
    VOCABULARY_NAMES_KEY,
    VocabularyLayoutError,
    feature_vocabulary,
    vocabulary_feature,
    vocabulary_names,
)
from miga_taxonomy.registry import (
    DESCRIPTOR_FIELDS,
    GripperInstance,
    GripperType,
    Platform,
    Substep,
    Taxonomy,
    TaxonomyError,
    default_taxonomy,
    index_map,
    load_taxonomy,
)

__all__ = [
    "DESCRIPTOR_FIELDS",
    "EEF_DELTA_ACTION_NAMES",
    "EEF_STATE_NAMES",
    "ENV_GRIPPER_KEY",
    "EPISODE_COLUMNS",
    "GRIPPER_KEYS",
    "GRIPPER_LEVELS",
    "OBS_GRIPPER_PREFIX",
    "OTHER_CATEGORY",
    "SUBSTEP_KEY",
    "TASK_CATEGORIES",
    "VOCABULARY_NAMES_KEY",
    "GripperInstance",
    "GripperType",
    "Platform",
    "Substep",
    "Taxonomy",
    "TaxonomyError",
    "VocabularyLayoutError",
    "default_taxonomy",
    "feature_vocabulary",
    "index_map",
    "load_taxonomy",
    "vocabulary_feature",
    "vocabulary_names",
]
