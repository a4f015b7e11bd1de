"""GVLA: the gripper-aware VLA policy as a LeRobot plugin (configuration / modeling / processor),
its ``miga`` EnvConfig (``env_config``), the benchmark protocol (``benchmark``) and the analysis
toolkit (``analysis``). The MiGA dataset format is the sibling package :mod:`miga_dataset`, which
works without the policy code; ``lerobot_gvla.miga`` is its deprecated old path.

Submodules import lazily: importing this package does not import torch.
"""

__version__ = "0.1.0"
