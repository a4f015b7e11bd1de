"""The MiGA benchmark: protocol (cells, seeds, presets), roll-ups in the paper's Table 2 layout,
``miga-benchmark`` (lerobot-eval plus the roll-up) and its sweep over datatrove executors.

Submodules import lazily; :mod:`lerobot_gvla.benchmark.protocol` and
:mod:`lerobot_gvla.benchmark.rollup` need neither torch nor LeRobot.
"""
