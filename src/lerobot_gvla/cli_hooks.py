"""The plugin's only changes to how LeRobot's console scripts report problems.

Installed when LeRobot imports the plugin (``lerobot-train`` / ``lerobot-eval`` do, before they parse
their arguments), by :func:`install`:

* **Config errors say why.** draccus turns any ``ValueError`` / ``TypeError`` raised while a config
  dataclass is built (``GVLAConfig.__post_init__``, ``MigaEnvConfig.__post_init__``) into
  ``ParsingError("Couldn't instantiate class X using the given arguments.")`` and drops the
  reason from the message LeRobot prints. :func:`install` makes such an error's text end with its
  cause (``...: Invalid backbone 'pi07'; valid: pi05, pi0``), so the reason is the last line shown.
* **Our own checks end in one line.** An uncaught error of the project's classes (a gripper
  vocabulary, taxonomy, MiGA format, MiGA env or config-parsing error) is printed as
  ``error: <reason>`` (the root of its ``raise ... from`` chain) instead of a traceback, exit status
  1. Any other exception keeps Python's traceback, and ``GVLA_TRACEBACK=1`` restores it for ours.
* **torchcodec's start-up noise is one line.** When FFmpeg's shared libraries are missing,
  LeRobot's ``lerobot.utils.import_utils`` logger prints torchcodec's ~90-line loading traceback
  before falling back to pyav; a filter on that logger keeps one line saying so.
* **A mistyped local path is one line, not a Hub error.** LeRobot hands any ``--policy.path`` that
  is not a folder to the Hub client, so ``--policy.path=outputs/nope`` ends in "Repo id must be in
  the form ..." or a long network traceback. ``PreTrainedConfig.from_pretrained`` (which every
  LeRobot command uses to resolve ``--policy.path``, from the command line or a config file) and
  LeRobot's reading of ``--config_path`` are wrapped: a value that is surely local
  (:func:`surely_local`) and is not a checkpoint folder raises :class:`CheckpointPathError` before
  the Hub is asked, printed as ``error: --policy.path=outputs/nope: no such checkpoint folder
  (valid: ...)``. A hub id (``user/repo``) goes to the Hub code as before; one that may also be a
  local folder (:func:`looks_local`: ``./user`` exists) gets the same line if the Hub refuses it.
* **The ``miga`` env's help starts with its own description.** draccus heads a config group with
  the comment above the field that holds it (for lerobot-eval's ``env`` field, a comment LeRobot
  wrote about the policy path); for the project's config classes the group is headed with the first
  paragraph of the class docstring instead.

:func:`check_hooks` raises if a LeRobot or draccus change left a hook without effect.
"""

from __future__ import annotations

import functools
import inspect
import logging
import os
import sys
from pathlib import Path
from types import TracebackType

#: draccus' wording when a dataclass cannot be built from the parsed values
DRACCUS_INSTANTIATE_PREFIX = "Couldn't instantiate class"
#: the LeRobot logger that reports an unloadable torchcodec, and the phrase it uses
TORCHCODEC_LOGGER = "lerobot.utils.import_utils"
TORCHCODEC_MARKER = "'torchcodec' is installed but cannot be loaded"
TORCHCODEC_ONE_LINE = (
    "torchcodec cannot be loaded (FFmpeg's shared libraries, versions 4 to 8, were not found); "
    "LeRobot decodes videos with pyav instead"
)
#: set to 1 to see full tracebacks for the project's own errors too
TRACEBACK_ENV = "GVLA_TRACEBACK"
#: what a policy path may be, named by every refusal
CHECKPOINT_VALID = (
    "valid: a folder holding config.json and the weights (model.safetensors), e.g. "
    "outputs/train/<run>/checkpoints/last/pretrained_model, or a hub id user/repo"
)
#: what ``--config_path`` may be
CONFIG_PATH_VALID = (
    "valid: a config file (.json / .yaml), a checkpoint's pretrained_model folder holding "
    "train_config.json, or a hub id user/repo"
)
#: where LeRobot saves a run's weights, below the folder a user may name instead
CHECKPOINT_SUBFOLDERS = ("pretrained_model", "checkpoints/last/pretrained_model")

_installed = False


class CheckpointPathError(FileNotFoundError):
    """A local path given for a checkpoint or config that is not one (the message says what is valid).

    Not a ``ValueError``: draccus would wrap that into "Couldn't instantiate class ..." when it is
    raised while a config is built; this one reaches the one-line error hook unchanged.
    """


def surely_local(value: str) -> bool:
    """Whether ``value`` cannot be a hub id: it starts with ``.``, ``/``, ``~`` or ``outputs``, or
    has more than one ``/``."""
    return value.startswith((".", "/", "~", "outputs")) or value.count("/") > 1


def looks_local(value: str) -> bool:
    """Whether ``value`` names a local path rather than a hub id ``user/repo``: :func:`surely_local`,
    or its parent folder exists here (a bare name: the current folder; ``user/repo`` where
    ``./user`` exists). Only the first kind is refused before the Hub is asked: ``lerobot/pi05_base``
    run from a folder that holds a ``lerobot/`` checkout is a hub id."""
    return surely_local(value) or Path(value).parent.is_dir()


def _subfolder_hint(path: Path) -> str:
    for sub in CHECKPOINT_SUBFOLDERS:
        if (path / sub / "config.json").is_file():
            return f"; did you mean {path / sub}?"
    return ""


def check_checkpoint_path(flag: str, value: str | os.PathLike[str]) -> None:
    """Raise :class:`CheckpointPathError` if ``value`` (given as ``flag``) is a folder without
    ``config.json``, or is :func:`surely_local` but no folder; anything else is left to the Hub
    code."""
    text = str(value)
    path = Path(text)
    if path.is_dir():
        if not (path / "config.json").is_file():
            raise CheckpointPathError(
                f"{flag}={text}: not a checkpoint folder (no config.json in it){_subfolder_hint(path)} "
                f"({CHECKPOINT_VALID})"
            )
        return
    if not surely_local(text):
        return
    if path.exists():
        reason = "a file, not a checkpoint folder"
    elif text.startswith("~") and path.expanduser().is_dir():
        reason = "no such checkpoint folder ('~' is not expanded here: write the full path)"
    else:
        reason = "no such checkpoint folder"
    raise CheckpointPathError(f"{flag}={text}: {reason} ({CHECKPOINT_VALID})")


def check_config_path(value: str | os.PathLike[str]) -> None:
    """Raise :class:`CheckpointPathError` if ``--config_path`` looks local but names nothing usable."""
    text = str(value)
    path = Path(text)
    if path.is_file():
        return
    if path.is_dir():
        if not (path / "train_config.json").is_file():
            raise CheckpointPathError(
                f"--config_path={text}: no train_config.json in that folder{_subfolder_hint(path)} "
                f"({CONFIG_PATH_VALID})"
            )
        return
    if surely_local(text) or path.suffix.lower() in (".json", ".yaml", ".yml"):
        from lerobot_gvla.checkpoints import missing_last_hint

        hint = missing_last_hint(text)  # a save killed between unlinking `last` and relinking it
        if hint:
            raise CheckpointPathError(f"--config_path={text}: no such file{hint}")
        raise CheckpointPathError(
            f"--config_path={text}: no such config file or folder ({CONFIG_PATH_VALID})"
        )


def policy_path_flag(value: str) -> str:
    """How the user gave the pretrained path ``value``: the flag named in a refusal."""
    from lerobot.configs import parser

    if parser.parse_arg("policy.path") == value:
        return "--policy.path"
    if parser.get_path_arg("policy") == value:
        return "policy.path (in --config_path)"
    return "pretrained path"


def _wrap_policy_from_pretrained() -> None:
    from lerobot.configs.policies import PreTrainedConfig

    original = PreTrainedConfig.__dict__["from_pretrained"].__func__
    if getattr(original, "gvla_hook", False):
        return

    @functools.wraps(original)
    def from_pretrained(cls, pretrained_name_or_path, *args, **kwargs):
        text = str(pretrained_name_or_path)
        flag = policy_path_flag(text)
        check_checkpoint_path(flag, text)
        if Path(text).is_dir():  # a truncated or overwritten file is named before anything loads
            from lerobot_gvla.checkpoints import check_pretrained_folder

            # the config alone is read here: the weights are required by the policy's loader
            check_pretrained_folder(Path(text), flag, require_weights=False)
        if not looks_local(text) or Path(text).exists():
            return original(cls, pretrained_name_or_path, *args, **kwargs)
        from huggingface_hub.errors import HFValidationError

        try:  # a hub id or a mistyped folder below an existing one: the Hub decides
            return original(cls, pretrained_name_or_path, *args, **kwargs)
        except (OSError, HFValidationError) as err:  # the Hub's answers (no such repo, offline, ...)
            raise CheckpointPathError(
                f"{flag}={text}: no such checkpoint folder, and the Hub did not provide it either "
                f"({type(err).__name__}) ({CHECKPOINT_VALID})"
            ) from None

    from_pretrained.gvla_hook = True  # type: ignore[attr-defined]
    PreTrainedConfig.from_pretrained = classmethod(from_pretrained)


def _wrap_config_path_reading() -> None:
    from lerobot.configs import parser

    original = parser.extract_path_fields_from_config
    if getattr(original, "gvla_hook", False):
        return

    @functools.wraps(original)
    def extract_path_fields_from_config(config_path: str, path_fields: list[str]) -> str:
        check_config_path(config_path)
        return original(config_path, path_fields)

    extract_path_fields_from_config.gvla_hook = True  # type: ignore[attr-defined]
    parser.extract_path_fields_from_config = extract_path_fields_from_config


def _wrap_group_description() -> None:
    from draccus.wrappers.dataclass_wrapper import DataclassWrapper

    original = DataclassWrapper.description
    if getattr(original.fget, "gvla_hook", False):
        return

    def description(self) -> str:
        cls = self.dataclass
        doc = cls.__doc__ or ""
        # dataclasses give an undocumented class its signature as __doc__: not a description
        if cls.__module__.split(".")[0] == "lerobot_gvla" and doc and not doc.startswith(f"{cls.__name__}("):
            return inspect.cleandoc(doc).split("\n\n")[0]
        return original.fget(self)

    description.gvla_hook = True  # type: ignore[attr-defined]
    DataclassWrapper.description = property(description)


def check_output_dir_writable(output_dir: Path) -> None:
    """Raise :class:`CheckpointError` unless ``lerobot-train`` can create its checkpoints below ``output_dir``.

    Checked before the first step: LeRobot would otherwise train until its first save and fail
    there, losing the steps.
    """
    from lerobot_gvla.checkpoints import CheckpointError

    folder = Path(output_dir).absolute()
    for candidate in (folder / "checkpoints", folder, *folder.parents):
        if candidate.exists():
            break
    if not candidate.is_dir():
        raise CheckpointError(f"--output_dir={output_dir}: {candidate} is a file, not a folder")
    import tempfile

    try:  # a real write, not os.access: it also sees read-only mounts, ACLs and root's rights
        fd, probe = tempfile.mkstemp(prefix=".gvla-write-probe-", dir=candidate)
    except OSError as err:
        raise CheckpointError(
            f"--output_dir={output_dir}: {candidate} is not writable ({err.strerror}), so no checkpoint "
            "could be saved; choose a writable --output_dir"
        ) from None
    os.close(fd)
    os.unlink(probe)


def _wrap_train_validate() -> None:
    """``TrainPipelineConfig.validate``: refuse an unwritable output folder and a partial resume point."""
    from lerobot.configs.train import TrainPipelineConfig

    original = TrainPipelineConfig.validate
    if getattr(original, "gvla_hook", False):
        return

    @functools.wraps(original)
    def validate(self) -> None:
        original(self)
        from lerobot_gvla.checkpoints import check_resumable

        if self.resume and self.checkpoint_path is not None and Path(self.checkpoint_path).is_dir():
            check_resumable(Path(self.checkpoint_path))
        if self.output_dir is not None and not self.job.is_remote:
            check_output_dir_writable(Path(self.output_dir))

    validate.gvla_hook = True  # type: ignore[attr-defined]
    TrainPipelineConfig.validate = validate


def _wrap_eval_post_init() -> None:
    """``EvalPipelineConfig.__post_init__`` (lerobot-eval, miga-benchmark): the env must fit the checkpoint."""
    from lerobot.configs.eval import EvalPipelineConfig

    original = EvalPipelineConfig.__post_init__
    if getattr(original, "gvla_hook", False):
        return

    @functools.wraps(original)
    def post_init(self) -> None:
        original(self)
        from lerobot.configs import parser

        from lerobot_gvla.env_config import fit_env_to_policy

        given = parser.parse_arg("env.image_size") is not None
        self.env = fit_env_to_policy(
            self.env, self.policy, getattr(self, "rename_map", None), image_size_given=given
        )

    post_init.gvla_hook = True  # type: ignore[attr-defined]
    EvalPipelineConfig.__post_init__ = post_init


def saving_checkpoint(original):
    """Wrap LeRobot's ``save_checkpoint``: a failed save leaves no partial folder and says so in one line.

    On a full disk (an ``OSError`` ENOSPC, or safetensors' "os error 28") or any other write error,
    the half-written step folder is removed (``last`` still names the previous checkpoint: LeRobot
    re-points it only after a save) and a :class:`~lerobot_gvla.checkpoints.CheckpointError` names
    the folder and how to resume. A complete save gets the umask's file modes (safetensors writes
    0600 files).
    """
    if getattr(original, "gvla_hook", False):
        return original

    @functools.wraps(original)
    def save_checkpoint(checkpoint_dir: Path, step: int, *args, **kwargs) -> None:
        import shutil

        from lerobot_gvla.checkpoints import CheckpointError, resume_hint, run_folder_of
        from miga_dataset.aggregate import is_out_of_space  # OSError or safetensors' text
        from miga_dataset.atomic import follow_umask_tree

        existed = Path(checkpoint_dir).exists()
        try:
            original(checkpoint_dir, step, *args, **kwargs)
        except Exception as err:
            if not (isinstance(err, OSError) or type(err).__name__ == "SafetensorError"):
                raise
            if not existed:
                shutil.rmtree(checkpoint_dir, ignore_errors=True)
            what = "no space left on the device" if is_out_of_space(err) else root_reason(err)
            removed = "the partial folder was removed" if not existed else "the folder is incomplete"
            raise CheckpointError(
                f"saving the checkpoint of step {step} to {checkpoint_dir} failed ({what}); {removed}"
                f"{resume_hint(run_folder_of(Path(checkpoint_dir)))}"
            ) from None  # the one-line printer shows the root of a `from` chain: this line is it
        follow_umask_tree(checkpoint_dir)

    save_checkpoint.gvla_hook = True  # type: ignore[attr-defined]
    return save_checkpoint


def _wrap_train_checkpoint_saving() -> None:
    """Wrap the ``save_checkpoint`` that ``lerobot-train``'s loop calls (its module imported it by name)."""
    from lerobot.common import train_utils

    train_utils.save_checkpoint = saving_checkpoint(train_utils.save_checkpoint)
    # lerobot-train's module (or `python -m lerobot.scripts.lerobot_train`, which runs as __main__)
    # bound the name at import time, before the plugin was imported
    for module in (sys.modules.get("lerobot.scripts.lerobot_train"), sys.modules.get("__main__")):
        fn = getattr(module, "save_checkpoint", None)
        if fn is not None and getattr(fn, "__module__", "") == train_utils.__name__:
            module.save_checkpoint = saving_checkpoint(fn)


def _parsing_error_str(self: BaseException) -> str:
    text = Exception.__str__(self)
    cause = self.__cause__
    if cause is not None and text.startswith(DRACCUS_INSTANTIATE_PREFIX):
        return f"{text.rstrip('.')}: {root_reason(cause)}"
    return text


def root_reason(exc: BaseException) -> str:
    """The message of the last exception in ``exc``'s ``raise ... from`` chain (one line)."""
    while exc.__cause__ is not None:
        exc = exc.__cause__
    text = str(exc) or type(exc).__name__
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


def own_error_types() -> tuple[type[BaseException], ...]:
    """The error classes whose uncaught instances are printed as one line."""
    from draccus.utils import ParsingError

    from lerobot_gvla.checkpoints import CheckpointError
    from lerobot_gvla.env_config import MigaEnvConfigError
    from miga_dataset.schema import MigaFormatError
    from miga_envs.errors import MigaEnvError
    from miga_taxonomy import TaxonomyError

    return (
        TaxonomyError,
        MigaFormatError,
        MigaEnvError,
        MigaEnvConfigError,
        ParsingError,
        CheckpointPathError,
        CheckpointError,
    )


class TorchcodecNoiseFilter(logging.Filter):
    """Shorten LeRobot's "torchcodec cannot be loaded" warning to one line."""

    def __init__(self) -> None:
        super().__init__()
        self.reported = False

    def filter(self, record: logging.LogRecord) -> bool:
        if TORCHCODEC_MARKER in record.getMessage():
            if self.reported:  # LeRobot asks more than once per run: say it once
                return False
            self.reported = True
            record.msg, record.args = TORCHCODEC_ONE_LINE, ()
            record.exc_info = record.exc_text = None
        return True


def _excepthook(
    previous, exc_type: type[BaseException], exc: BaseException, tb: TracebackType | None
) -> None:
    if os.environ.get(TRACEBACK_ENV, "") not in ("", "0") or not _is_own(exc):
        previous(exc_type, exc, tb)
        return
    if _close_progress_bars():  # else they redraw after the message, at interpreter exit
        print(file=sys.stderr)  # the cursor may stand after a bar's remains
    sys.stderr.flush()
    print(f"error: {root_reason(exc)}", file=sys.stderr)


def _close_progress_bars() -> bool:
    """Close every open tqdm bar; whether there was one."""
    tqdm = sys.modules.get("tqdm")
    bars = list(getattr(getattr(tqdm, "tqdm", None), "_instances", None) or [])
    for bar in bars:
        try:
            bar.leave = False
            bar.close()
        except Exception:  # a bar that cannot close must not hide the error
            pass
    return bool(bars)


def _is_own(exc: BaseException) -> bool:
    from miga_taxonomy import TaxonomyError  # the standard library only: importable when the rest is not

    if isinstance(exc, TaxonomyError):  # e.g. a bad MIGA_TAXONOMY_PATH, which miga_envs' import reads
        return True
    try:
        types = own_error_types()
    except Exception:  # a half-installed environment: never hide the original error
        return False
    return isinstance(exc, types)


def install() -> None:
    """Install the hooks (idempotent)."""
    global _installed
    if _installed:
        return
    from draccus.utils import ParsingError

    ParsingError.__str__ = _parsing_error_str
    logger = logging.getLogger(TORCHCODEC_LOGGER)
    if not any(isinstance(f, TorchcodecNoiseFilter) for f in logger.filters):
        logger.addFilter(TorchcodecNoiseFilter())
    previous = sys.excepthook

    def hook(exc_type, exc, tb):
        _excepthook(previous, exc_type, exc, tb)

    hook.gvla_hook = True  # type: ignore[attr-defined]
    sys.excepthook = hook
    _wrap_policy_from_pretrained()
    _wrap_config_path_reading()
    _wrap_group_description()
    _wrap_train_validate()
    _wrap_eval_post_init()
    _wrap_train_checkpoint_saving()
    _installed = True


def check_hooks() -> None:
    """Raise ``RuntimeError`` if LeRobot or draccus changed so that a hook no longer applies."""
    from draccus.parsers import decoding
    from draccus.wrappers.dataclass_wrapper import DataclassWrapper
    from lerobot.configs import eval as eval_config
    from lerobot.configs import parser, train
    from lerobot.utils import import_utils

    problems = []
    # where LeRobot reads --policy.path: both must resolve it through PreTrainedConfig.from_pretrained
    for where, fn in (
        ("EvalPipelineConfig.__post_init__", eval_config.EvalPipelineConfig.__post_init__),
        (
            "TrainPipelineConfig._resolve_pretrained_from_cli",
            train.TrainPipelineConfig._resolve_pretrained_from_cli,
        ),
    ):
        source = inspect.getsource(fn)
        if 'get_path_arg("policy")' not in source or "PreTrainedConfig.from_pretrained(" not in source:
            problems.append(f"lerobot.configs {where} no longer resolves --policy.path with from_pretrained")
    wrap_source = inspect.getsource(parser.wrap)
    if "extract_path_fields_from_config(config_path_cli" not in wrap_source:
        problems.append(
            "lerobot.configs.parser.wrap no longer reads --config_path with extract_path_fields_from_config"
        )
    if not isinstance(inspect.getattr_static(DataclassWrapper, "description"), property):
        problems.append("draccus DataclassWrapper.description is no longer a property")
    if DRACCUS_INSTANTIATE_PREFIX not in inspect.getsource(decoding.decode_dataclass):
        problems.append(
            "draccus.parsers.decoding.decode_dataclass no longer says " + DRACCUS_INSTANTIATE_PREFIX
        )
    source = inspect.getsource(import_utils.get_safe_default_video_backend)
    if TORCHCODEC_MARKER not in source or import_utils.__name__ != TORCHCODEC_LOGGER:
        problems.append(f"{TORCHCODEC_LOGGER}.get_safe_default_video_backend changed its torchcodec warning")
    if problems:
        raise RuntimeError(
            "lerobot_gvla.cli_hooks no longer matches its dependencies: " + "; ".join(problems)
        )
