"""Registers GVLA's components with LeRobot's registries (imported by the discovery shim).

* ``gvla`` in ``PreTrainedConfig``'s registry (LeRobot then finds ``GVLAPolicy`` in
  ``lerobot_gvla.modeling_gvla`` and ``make_gvla_pre_post_processors`` in
  ``lerobot_gvla.processor_gvla`` by naming convention);
* the ``gvla_gripper_processor`` and ``gvla_tokenizer_processor`` steps in
  ``ProcessorStepRegistry``, so a saved GVLA pipeline loads with ``from_pretrained``.

It also installs :mod:`lerobot_gvla.cli_hooks` (config errors that say why, the project's own errors
as one line, torchcodec's start-up traceback as one line). The modeling module (transformers
models) is not imported here.
"""

from lerobot_gvla import cli_hooks

cli_hooks.install()

from lerobot_gvla import (  # noqa: E402, F401  (import side effects: registration)
    configuration_gvla,  # the "gvla" policy config
    env_config,  # the "miga" EnvConfig for lerobot-eval
    processor_gvla,  # the gvla_* processor steps
)
