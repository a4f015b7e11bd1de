"""The paper's analysis toolkit (``gvla-analyze``): PE, CAPD, LPA, GCS, S_type, embedding heatmaps.

``metrics`` holds the metrics as pure array functions, ``normalization`` the checkpoint's action
normaliser (PE and CAPD are reported in its space, with the raw-unit figures beside them),
``probe`` the logistic-regression probe, ``capture`` the forward hooks that pool per-layer hidden
states, ``encodings`` the gripper encodings of each tokenizer, ``runner`` the analysis of one
checkpoint on one dataset split and ``cli`` the console script.
"""

from .metrics import (
    capd,
    cosine_similarity_matrix,
    gripper_contribution_score,
    linear_probe_accuracy,
    prediction_error,
    prediction_error_per_dim,
    type_clustering,
    type_sensitivity,
    type_sensitivity_normalized,
    within_type_std,
)

__all__ = [
    "capd",
    "cosine_similarity_matrix",
    "gripper_contribution_score",
    "linear_probe_accuracy",
    "prediction_error",
    "prediction_error_per_dim",
    "type_clustering",
    "type_sensitivity",
    "type_sensitivity_normalized",
    "within_type_std",
]
