"""The dataset format's old import path (``lerobot_gvla.miga``) still works for one release: the same
module objects as ``miga_dataset``, with a DeprecationWarning."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_old_path_gives_the_new_modules_and_warns():
    code = textwrap.dedent(
        """
        import warnings
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import lerobot_gvla.miga.schema as old_schema
            from lerobot_gvla.miga import MigaMetadata as OldMetadata
            from lerobot_gvla.miga.scripts.generate import GenerateConfig as OldConfig
        import miga_dataset
        import miga_dataset.schema
        from miga_dataset.scripts.generate import GenerateConfig
        assert old_schema is miga_dataset.schema, old_schema
        assert OldMetadata is miga_dataset.MigaMetadata
        assert OldConfig is GenerateConfig
        # an error raised by new code is caught under its old name
        try:
            raise miga_dataset.schema.MigaFormatError("x")
        except old_schema.MigaFormatError:
            pass
        moved = [w for w in caught if issubclass(w.category, DeprecationWarning) and "miga_dataset" in str(w.message)]
        assert len(moved) == 1, [str(w.message) for w in caught]
        try:
            import lerobot_gvla.miga.no_such_module  # noqa: F401
        except ModuleNotFoundError as err:
            assert "no_such_module" in str(err)
        else:
            raise AssertionError("a missing submodule imported")
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
