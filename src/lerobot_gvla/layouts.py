"""Which action / state layout a gvla checkpoint was trained on, and the checks that keep it there.

A checkpoint's normalizer statistics and its action head's output dimensions mean one layout: the
8-D eef state / 7-D eef-delta action of MiGA's simulator, LeRobot's joint-position layout of one arm
(``<joint>.pos`` names, e.g. an SO-101 recording or ``miga-generate --action_layout=joint_pos``) or
a dataset's own. Training records the training dataset's layout in the config
(``trained_layout``: per ``state`` / ``action`` the layout name, the feature names and the
dimension), and it is checked where the checkpoint meets other data, before anything runs:

* :func:`check_layout_fits` (``GVLAPolicy.from_pretrained``): a dataset handed to an existing
  checkpoint (``lerobot-train --policy.path=<checkpoint>``) must have the checkpoint's layout, and
  an environment (``lerobot-eval``: the policy's output features are the env's) the checkpoint's
  action dimension;
* :class:`GVLALayoutCheckStep` (first step of the preprocessor): a live observation (a robot under
  ``lerobot-rollout``, an env) must carry a state of the checkpoint's dimension, else the error
  names the checkpoint's layout instead of a shape error deep in the normalizer.

Another layout is a new run: ``--policy.type=gvla --policy.init_from=<checkpoint>`` keeps the
weights (pi0 / pi0.5 pad state and action to ``max_state_dim`` / ``max_action_dim``) and builds
processors for the new dataset's layout.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.lerobot_types import EnvTransition, TransitionKey
from lerobot.processor import ProcessorStep, ProcessorStepRegistry
from lerobot.utils.constants import ACTION, OBS_STATE

from miga_dataset.schema import LayoutMismatchError, describe_layout, feature_layout

#: ``trained_layout`` entries: what -> feature key
LAYOUT_KEYS = {"state": OBS_STATE, "action": ACTION}
NEW_RUN_HINT = (
    "a checkpoint runs and fine-tunes on the layout it was trained on; for data of another layout start a "
    "new run with --policy.type=gvla --policy.init_from=<checkpoint> (keeps the weights, builds processors "
    "for the new layout), or record / generate data in the checkpoint's layout "
    "(miga-generate --action_layout=eef_delta|joint_pos)"
)


def features_layout(features: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """``{"state": {...}, "action": {...}}``: layout name, names and dimension of LeRobot dataset features
    (the layout name by the rule the MiGA writer and tagger record, :func:`~miga_dataset.schema.feature_layout`)."""
    out: dict[str, dict[str, Any]] = {}
    for what, key in LAYOUT_KEYS.items():
        ft = features.get(key) or {}
        shape = list(ft.get("shape") or [])
        dim = int(shape[0]) if len(shape) == 1 else None
        names = ft.get("names")
        names = [str(n) for n in names] if isinstance(names, list | tuple) else None
        out[what] = {"layout": feature_layout(key, ft), "names": names, "dim": dim}
    return out


def describe(entry: Mapping[str, Any]) -> str:
    """``joint_pos (6-D: shoulder_pan.pos, ...)`` for one ``trained_layout`` entry."""
    return describe_layout(str(entry.get("layout")), entry.get("names"), entry.get("dim"))


def _label(dataset_meta: Any) -> str:
    repo = getattr(dataset_meta, "repo_id", None)
    root = getattr(dataset_meta, "root", None)
    return f"dataset {repo or root}" if (repo or root) else "the dataset"


def record_trained_layout(config: Any, dataset_meta: Any | None) -> None:
    """Training (a policy built with its dataset): remember the dataset's layout in the config."""
    features = getattr(dataset_meta, "features", None)
    if isinstance(features, Mapping) and (OBS_STATE in features or ACTION in features):
        config.trained_layout = features_layout(features)


def check_layout_fits(config: Any, dataset_meta: Any | None) -> None:
    """Before building anything: the data an existing checkpoint meets has the layout it was trained on."""
    trained = getattr(config, "trained_layout", None)
    if not trained:  # a checkpoint from before layouts were recorded
        return
    features = getattr(dataset_meta, "features", None)
    if isinstance(features, Mapping):
        theirs = features_layout(features)
        for what in LAYOUT_KEYS:
            ours = trained.get(what) or {}
            named = theirs[what]["names"] is not None and ours.get("names") is not None
            if theirs[what]["dim"] != ours.get("dim") or (named and theirs[what]["names"] != ours["names"]):
                raise LayoutMismatchError(
                    f"{_label(dataset_meta)}: its {what} is in the layout {describe(theirs[what])}, this "
                    f"checkpoint was trained on {describe(ours)}; {NEW_RUN_HINT}"
                )
        return
    out = (getattr(config, "output_features", None) or {}).get(ACTION)
    ours = trained.get("action") or {}
    if out is not None and ours.get("dim") is not None and int(out.shape[0]) != int(ours["dim"]):
        raise LayoutMismatchError(
            f"the environment's action has {int(out.shape[0])} values (the miga env's default eef_delta layout "
            f"has 7), this checkpoint was trained on the action layout {describe(ours)}; {NEW_RUN_HINT}"
        )


@ProcessorStepRegistry.register(name="gvla_layout_check")
@dataclass
class GVLALayoutCheckStep(ProcessorStep):
    """Refuses an observation whose state does not have the checkpoint's state dimension.

    Attributes:
        trained_layout: the checkpoint's ``trained_layout`` (None: nothing is checked).
    """

    trained_layout: dict[str, dict[str, Any]] | None = None

    def __call__(self, transition: EnvTransition) -> EnvTransition:
        state = (self.trained_layout or {}).get("state") or {}
        dim = state.get("dim")
        observation = transition.get(TransitionKey.OBSERVATION) or {}
        value = observation.get(OBS_STATE) if isinstance(observation, Mapping) else None
        if dim is None or value is None:
            return transition
        got = int(value.shape[-1]) if hasattr(value, "shape") else len(value)
        if got != int(dim):
            action = (self.trained_layout or {}).get("action") or {}
            raise LayoutMismatchError(
                f"the observation's {OBS_STATE} has {got} values, this checkpoint was trained on the state layout "
                f"{describe(state)} (action {describe(action)}): the robot or env runs another layout; "
                f"{NEW_RUN_HINT}"
            )
        return transition

    def get_config(self) -> dict[str, Any]:
        return {"trained_layout": self.trained_layout}

    def transform_features(
        self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]
    ) -> dict[PipelineFeatureType, dict[str, PolicyFeature]]:
        return features
