"""Fixtures of the task-suite tests; helpers live in ``tasks_testlib``."""

import numpy as np
import pytest


@pytest.fixture
def patch_held(monkeypatch):
    """Make the task's ``gripper_touches`` report contact with the listed body ids (constructed
    states)."""

    def _patch(env, body_ids):
        ids = set(np.asarray(body_ids, dtype=int).tolist())
        task = env.unwrapped.task_def
        monkeypatch.setattr(task, "gripper_touches", lambda data, body_id: int(body_id) in ids)

    return _patch
