"""The MiGA dataset format on LeRobotDataset v3: keys, shapes, names and metadata columns.

Everything here is plain data (no LeRobot, no MuJoCo): the writer, the validator, the importer and
the tagger all read the format from this module, and ``docs/dataset_format.md`` documents it.

Layout of a MiGA dataset (a valid LeRobotDataset v3.0 folder):

* frame features (``meta/info.json``): the cameras, LeRobot-native depth videos, state, action,
  the gripper identity as indices into the dataset's vocabulary and the sub-step index;
* per-episode metadata: extra ``miga/...`` columns of LeRobot's own episodes table
  (``meta/episodes/chunk-*/file-*.parquet``), so ``LeRobotDataset(..., episode_filter=...)`` can
  select on them and LeRobot's aggregation carries them;
* dataset-level metadata: ``meta/miga.json`` (format version, sub-step descriptions, gripper
  descriptors, and a cached copy of the vocabularies).

The vocabularies of record live in the features themselves: each ``observation.gripper.<level>``
feature and the ``substep_index`` feature store, in their ``names``, the list their values index
into (``{"vocabulary": [...]}``, see :mod:`miga_taxonomy.keys`). LeRobot keeps and compares
``names`` in every tool it has, so its own merge and edit operations keep the identity right.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from miga_taxonomy import (
    EEF_DELTA_ACTION_NAMES,
    EEF_STATE_NAMES,
    OTHER_CATEGORY,
    default_taxonomy,
    vocabulary_feature,
)
from miga_taxonomy import TASK_CATEGORIES as BENCHMARK_CATEGORIES
from miga_taxonomy.keys import EPISODE_COLUMNS as EPISODE_COLUMNS  # re-exported
from miga_taxonomy.keys import GRIPPER_KEYS as GRIPPER_KEYS
from miga_taxonomy.keys import GRIPPER_LEVELS as GRIPPER_LEVELS
from miga_taxonomy.keys import SUBSTEP_KEY as SUBSTEP_KEY

#: 2.0: the vocabularies live in the features' ``names`` (1.x kept them in ``meta/miga.json`` only)
FORMAT_VERSION = "2.0"
#: format versions this code reads (same major version)
SUPPORTED_FORMAT_MAJOR = 2
#: the command that upgrades an older dataset and rebuilds a dropped ``meta/miga.json``
REPAIR_COMMAND = "miga-repair --repo_id=<repo_id> --root=<dataset folder>"

MIGA_INFO_PATH = "meta/miga.json"

# --- frame features ------------------------------------------------------------------------------
IMAGE_KEY_PREFIX = "observation.images."
DEPTH_SUFFIX = "_depth"  # LeRobot's own convention for depth cameras (e.g. robots/so_follower)
STATE_KEY = "observation.state"
ENV_STATE_KEY = "observation.environment_state"
ACTION_KEY = "action"
#: ``GRIPPER_KEYS`` / ``GRIPPER_LEVELS`` / ``SUBSTEP_KEY`` (from :mod:`miga_taxonomy.keys`): the
#: sub-step label is a supervision target, not an observation, so it lives outside the
#: ``observation.`` namespace (like ``task_index``) and LeRobot's ``dataset_to_policy_features``
#: never turns it into a policy input.

DEFAULT_CAMERAS = ("front", "wrist")
STATE_DIM = 8
ACTION_DIM = 7
STATE_NAMES = list(EEF_STATE_NAMES)
ACTION_NAMES = list(EEF_DELTA_ACTION_NAMES)
IMAGE_NAMES = ["height", "width", "channels"]

#: sub-step label used where no sub-step annotation exists (imported and tagged data)
UNSEGMENTED = "unsegmented"
UNSEGMENTED_DESCRIPTION = "no sub-step annotation: the whole episode is one segment"

# --- per-episode metadata (extra columns of LeRobot's episodes table) --------------------------
#: ``EPISODE_COLUMNS`` (from :mod:`miga_taxonomy.keys`): field -> column of the episodes table
#: python type of each per-episode field
EPISODE_FIELD_TYPES = {
    "platform": str,
    "type": str,
    "instance": str,
    "task_name": str,
    "category": str,
    "strategy": str,
    "success": bool,
    "failure_mode": str,
    "origin": str,
    "seed": int,
    "gripper_description": str,
}

#: what an episode's ``category`` may be: a benchmark category, or "other" for outside recordings
TASK_CATEGORIES = (*BENCHMARK_CATEGORIES, OTHER_CATEGORY)
#: ``miga.json`` ``state_layout`` / ``action_layout``: the MiGA eef layouts above; ``joint_pos``,
#: LeRobot's joint-position layout (``<joint>.pos`` per arm joint, then ``gripper.pos``: the feature
#: names of LeRobot's robot classes, what ``miga-generate --action_layout=joint_pos`` writes and what
#: a tagged LeRobot recording of a joint-position arm has); or ``native`` (a tagged recording keeps
#: its own state / action, e.g. unnamed or in another robot's units)
STATE_LAYOUT = "miga_eef8"
ACTION_LAYOUT = "miga_eef_delta7"
JOINT_POS_LAYOUT = "joint_pos"
NATIVE_LAYOUT = "native"
#: the layouts each of ``state_layout`` / ``action_layout`` may name
STATE_LAYOUTS = (STATE_LAYOUT, JOINT_POS_LAYOUT, NATIVE_LAYOUT)
ACTION_LAYOUTS = (ACTION_LAYOUT, JOINT_POS_LAYOUT, NATIVE_LAYOUT)
#: the simulator's ``action_layout`` values (``miga-generate --action_layout``) -> the dataset layouts
ENV_LAYOUTS = {"eef_delta": (STATE_LAYOUT, ACTION_LAYOUT), "joint_pos": (JOINT_POS_LAYOUT, JOINT_POS_LAYOUT)}
#: the name that ends every joint-position layout (LeRobot's gripper motor)
GRIPPER_POS_NAME = "gripper.pos"
ORIGINS = ("generated", "imported", "tagged")
#: how a failure demonstration came about ("" for a success): the injected ``drop`` (where no
#: expert failure mode applies, and in the synthetic source), the experts' own modes, or
#: ``natural`` (failed by itself). Other
#: lower-case identifiers are accepted (new expert modes).
FAILURE_MODES = ("", "drop", "natural", "early_release", "missed_grasp", "wrong_strategy")


class MigaFormatError(ValueError):
    """Input that does not fit the MiGA format (the message names the input and what is valid)."""


class LayoutMismatchError(MigaFormatError):
    """Data of one action / state layout meets data or a checkpoint of another."""


def rgb_key(camera: str) -> str:
    return f"{IMAGE_KEY_PREFIX}{camera}"


def depth_key(camera: str) -> str:
    return f"{IMAGE_KEY_PREFIX}{camera}{DEPTH_SUFFIX}"


def miga_features(
    image_size: int | tuple[int, int] | None,
    cameras: Sequence[str] = DEFAULT_CAMERAS,
    depth_cameras: Sequence[str] = DEFAULT_CAMERAS,
    env_state_dim: int | None = None,
    use_videos: bool = True,
    vocabulary: Mapping[str, Sequence[str]] | None = None,
    substep_vocabulary: Sequence[str] | None = None,
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
) -> dict[str, dict]:
    """The LeRobot ``features`` dict of a MiGA dataset.

    ``image_size`` is ``H`` or ``(H, W)``; ``None`` (with no cameras) records no images.
    ``state_names`` / ``action_names``: the per-dimension names of ``observation.state`` /
    ``action`` (their length is the dimension); ``None``: the MiGA eef layouts (8-D state, 7-D
    eef-delta action). Each must be a layout of :func:`classify_layout` other than ``native``.
    Depth cameras follow LeRobot's native convention: key ``observation.images.<cam>_depth``,
    shape ``(H, W, 1)``, ``info.is_depth_map = True``; floats are metres.
    """
    features: dict[str, dict] = {}
    if cameras or depth_cameras:
        if image_size is None:
            raise MigaFormatError("image_size is required when cameras are recorded")
        h, w = (image_size, image_size) if isinstance(image_size, int) else tuple(image_size)
        if h <= 0 or w <= 0:
            raise MigaFormatError(f"image_size must be positive, got {image_size!r}")
        dtype = "video" if use_videos else "image"
        for cam in cameras:
            features[rgb_key(cam)] = {"dtype": dtype, "shape": (h, w, 3), "names": list(IMAGE_NAMES)}
        for cam in depth_cameras:
            features[depth_key(cam)] = {
                "dtype": dtype,
                "shape": (h, w, 1),
                "names": list(IMAGE_NAMES),
                "info": {"is_depth_map": True},
            }
    state = list(STATE_NAMES if state_names is None else state_names)
    action = list(ACTION_NAMES if action_names is None else action_names)
    for key, names in ((STATE_KEY, state), (ACTION_KEY, action)):
        if classify_layout(key, names, len(names)) == NATIVE_LAYOUT:
            raise MigaFormatError(
                f"{key} names {names} are neither the MiGA eef layout ({layout_names(key)}) nor a "
                f"joint-position layout (distinct '<joint>.pos' names ending with {GRIPPER_POS_NAME!r})"
            )
    features[STATE_KEY] = {"dtype": "float32", "shape": (len(state),), "names": state}
    if env_state_dim:
        features[ENV_STATE_KEY] = {"dtype": "float32", "shape": (int(env_state_dim),), "names": None}
    features[ACTION_KEY] = {"dtype": "float32", "shape": (len(action),), "names": action}
    features.update(identity_features(vocabulary, substep_vocabulary))
    return features


def default_vocabulary() -> dict[str, list[str]]:
    """The whole taxonomy's gripper vocabulary (level -> names): every writer's default."""
    return default_taxonomy().vocabulary()


def default_substep_vocabulary() -> list[str]:
    """The whole taxonomy's sub-step vocabulary: every writer's default."""
    return default_taxonomy().substep_vocabulary()


def check_vocabulary(vocabulary: Mapping[str, Sequence[str]]) -> dict[str, list[str]]:
    """``vocabulary`` as level -> list of names; an error naming what is wrong otherwise."""
    if not isinstance(vocabulary, Mapping) or set(vocabulary) != set(GRIPPER_LEVELS):
        got = sorted(vocabulary) if isinstance(vocabulary, Mapping) else type(vocabulary).__name__
        raise MigaFormatError(
            f"a gripper vocabulary needs exactly the levels {list(GRIPPER_LEVELS)}, got {got}"
        )
    out = {}
    for level in GRIPPER_LEVELS:
        names = [str(n) for n in vocabulary[level]]
        if not names or len(set(names)) != len(names):
            raise MigaFormatError(f"vocabulary[{level!r}] must list distinct names, got {names}")
        out[level] = names
    return out


def identity_features(
    vocabulary: Mapping[str, Sequence[str]] | None = None, substep_vocabulary: Sequence[str] | None = None
) -> dict[str, dict]:
    """The gripper-identity and sub-step features (what ``miga-tag`` adds to any dataset).

    Each feature stores the vocabulary its values index into in its ``names``; the default is the
    whole taxonomy's (``default_taxonomy().vocabulary()`` / ``.substep_vocabulary()``), so
    datasets written with the same taxonomy have identical features.
    """
    vocab = check_vocabulary(default_vocabulary() if vocabulary is None else vocabulary)
    subs = list(default_substep_vocabulary() if substep_vocabulary is None else substep_vocabulary)
    if not subs:
        raise MigaFormatError("the sub-step vocabulary is empty; the taxonomy has no [substep.*] entries")
    out = {GRIPPER_KEYS[level]: vocabulary_feature(vocab[level]) for level in GRIPPER_LEVELS}
    out[SUBSTEP_KEY] = vocabulary_feature(subs)
    return out


def index_keys() -> tuple[str, ...]:
    """Frame columns whose values index into a vocabulary stored in their feature's ``names``."""
    return (*GRIPPER_KEYS.values(), SUBSTEP_KEY)


def check_format_version(version: object, where: str = MIGA_INFO_PATH) -> None:
    """A clear error unless ``version`` is a format this code reads (1.x points at the upgrade)."""
    if not isinstance(version, str) or not version.split(".")[0].isdigit():
        raise MigaFormatError(
            f"{where}: format_version must be a string like {FORMAT_VERSION!r}, got {version!r}"
        )
    major = int(version.split(".")[0])
    if major < SUPPORTED_FORMAT_MAJOR:
        raise MigaFormatError(
            f"{where}: format_version {version!r} is an older MiGA layout (its gripper and sub-step "
            f"vocabularies live only in meta/miga.json, not in the features' names); upgrade the dataset "
            f"in place with `{REPAIR_COMMAND}`"
        )
    if major != SUPPORTED_FORMAT_MAJOR:
        raise MigaFormatError(
            f"{where}: format_version {version!r} is not supported by this version of lerobot_gvla "
            f"(supported: {SUPPORTED_FORMAT_MAJOR}.x)"
        )


# --- action / state layouts ----------------------------------------------------------------------
def layout_names(key: str) -> list[str]:
    """The names of the MiGA eef layout of ``key`` (``observation.state`` or ``action``)."""
    return list(STATE_NAMES if key == STATE_KEY else ACTION_NAMES)


def is_joint_pos_names(names: object) -> bool:
    """Whether ``names`` is a joint-position layout: distinct ``<joint>.pos`` names, ``gripper.pos`` last."""
    return (
        isinstance(names, list | tuple)
        and len(names) >= 2
        and all(isinstance(n, str) and n.endswith(".pos") and len(n) > 4 for n in names)
        and names[-1] == GRIPPER_POS_NAME
        and len(set(names)) == len(names)
    )


def classify_layout(key: str, names: object, dim: int | None) -> str:
    """The layout a ``key`` feature (``observation.state`` / ``action``) of ``dim`` values named
    ``names`` is in: the MiGA eef layout (its exact names, or unnamed with its dimension, as older
    tagged recordings are), ``joint_pos`` (see :func:`is_joint_pos_names`), else ``native``."""
    eef = STATE_LAYOUT if key == STATE_KEY else ACTION_LAYOUT
    eef_names = layout_names(key)
    if dim == len(eef_names) and (names is None or list(names) == eef_names):
        return eef
    if is_joint_pos_names(names) and dim == len(names):  # type: ignore[arg-type]
        return JOINT_POS_LAYOUT
    return NATIVE_LAYOUT


def feature_layout(key: str, feature: Mapping | None) -> str:
    """The layout of one LeRobot feature spec of ``key``: a 1-D float vector is classified by
    :func:`classify_layout`; anything else (missing, images, integer or multi-dimensional) is ``native``."""
    ft = feature or {}
    shape = list(ft.get("shape") or [])
    if "float" not in str(ft.get("dtype")) or len(shape) != 1:
        return NATIVE_LAYOUT
    return classify_layout(key, ft.get("names"), int(shape[0]))


def features_layouts(features: Mapping[str, Mapping]) -> tuple[str, str]:
    """``(state layout, action layout)`` of a LeRobot ``features`` dict (see :func:`feature_layout`)."""
    return feature_layout(STATE_KEY, features.get(STATE_KEY)), feature_layout(
        ACTION_KEY, features.get(ACTION_KEY)
    )


def describe_layout(layout: str, names: Sequence[str] | None, dim: int | None = None) -> str:
    """One phrase naming a layout for error messages: ``joint_pos (6-D: shoulder_pan.pos, ...)``."""
    dim = len(names) if dim is None and names is not None else dim
    shown = ""
    if names is not None and layout != STATE_LAYOUT and layout != ACTION_LAYOUT:
        listed = list(names)
        shown = ": " + ", ".join(listed[:8]) + (", ..." if len(listed) > 8 else "")
    return f"{layout} ({dim}-D{shown})" if dim is not None else layout
