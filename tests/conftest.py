"""Root of the test suite: makes ``tests/`` importable, so every folder shares ``cli_testlib``.

Per-folder helpers keep unique module names (``envs_testlib``, ``miga_testlib``, ...): pytest's
default import mode puts each test folder on ``sys.path``, where two modules of one name would clash.
"""
