"""Drivers of the paper's experiments over the project's console scripts (see docs/results.md).

Run one as ``python -m experiments.<name> --scale={smoke,mini,full}``: ``table2``, ``table3``,
``table4``, ``probing``, ``adaptation``. Every driver only runs ``miga-generate``,
``lerobot-train``, ``miga-benchmark`` and ``gvla-analyze`` as subprocesses, resumes where it
stopped, and writes its table as JSON + Markdown + PNG.
"""
