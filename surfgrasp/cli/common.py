"""What every `surfgrasp` subcommand shares: exit codes, the one-line error, the argument
parser and its validators, the project's config and the trained surface models.

Nothing here imports torch, trimesh or PyBullet at module level, so `surfgrasp --help` and
argument errors stay instant.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from surfgrasp.config.inputs import InputLimits
    from surfgrasp.sim.config import ScanConfig, SimConfig
    from surfgrasp.transfer.auto import Calibration
    from surfgrasp.transfer.config import AutoConfig, TransferConfig
    from surfgrasp.transfer.surface_model import SurfaceModel


class ExitCode(IntEnum):
    """Exit status of every subcommand (README, "Exit status")."""

    OK = 0  # success: grasp accepted, object lifted, table printed
    REJECTED = 1  # the run worked, the answer is no: fit error above the threshold or a failed lift
    BAD_INPUT = 2  # an argument, file or config the command cannot use; one line says which
    INTERNAL = 3  # a bug or an environment failure; the traceback with -v


class CliError(Exception):
    """A user error: printed as one line, exit status 2 (ExitCode.BAD_INPUT)."""


def one_line(text: str) -> str:
    """``text`` with its lines joined, so every message is a single line; OmegaConf's
    ``full_key: ... object_type=...`` trailer (the key is named already) is dropped."""
    joined = " ".join(part.strip() for part in str(text).splitlines() if part.strip())
    return re.sub(r"\s*full_key: \S*( reference_type=\S*)?( object_type=\w*)?", "", joined)


def import_pybullet_quietly() -> None:
    """Import pybullet with the C-level stderr muted: its import prints a build-time banner
    there, which would turn every one-line message into two. Later imports are no-ops."""
    if "pybullet" in sys.modules:
        return
    import os

    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            try:
                import pybullet  # noqa: F401
            except ImportError:  # reported by whatever needs it
                pass
    finally:
        os.dup2(saved, 2)
        os.close(saved)


# -- the parser ---------------------------------------------------------------------------
class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (no usage block) and exits 2."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {one_line(message)} (see `{self.prog} --help`)", file=sys.stderr)
        raise SystemExit(ExitCode.BAD_INPUT)


def add_verbose(parser: argparse.ArgumentParser) -> None:
    """-v/--verbose, accepted before or after the subcommand."""
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        default=argparse.SUPPRESS,
        help="log progress to stderr; print the traceback of an internal error",
    )


# -- argument validators (argparse ``type=``; the message follows "argument --x: ") --------
def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number ({what})") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"'{text}' is not allowed: {what} must be a finite number")
    return value


def finite_float(what: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        return _number(text, what)

    return parse


def positive_float(what: str, hint: str = "") -> Callable[[str], float]:
    def parse(text: str) -> float:
        value = _number(text, what)
        if value <= 0:
            raise argparse.ArgumentTypeError(f"'{text}' is not allowed: {what} must be > 0{hint}")
        return value

    return parse


def int_in(what: str, lo: int, hi: int | None = None, hint: str = "") -> Callable[[str], int]:
    """An integer in [lo, hi]."""
    allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer ({what}, {allowed})") from None
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"{value} is not allowed: {what} must be {allowed}{hint}")
        return value

    return parse


SEED_MAX = 2**32 - 1  # numpy, torch and PyBullet all take it
seed_arg = int_in("a seed", 0, SEED_MAX)
scale_arg = positive_float(
    "metres per mesh unit", " (e.g. 0.001 for a mesh in millimetres; a negative scale would mirror it)"
)


def device_arg(text: str) -> str:
    """A torch device this machine has: cpu, cuda, cuda:N or mps."""
    if text == "cpu":  # the default: no torch import for argument parsing
        return text
    import torch

    try:
        dev = torch.device(text)
    except (RuntimeError, ValueError):
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a torch device (use cpu, cuda, cuda:N or mps)"
        ) from None
    if dev.type == "cuda":
        n = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if n == 0:
            raise argparse.ArgumentTypeError(f"'{text}': this machine has no CUDA device (use cpu)")
        if dev.index is not None and dev.index >= n:
            raise argparse.ArgumentTypeError(
                f"'{text}': this machine has {n} CUDA device(s), cuda:0..cuda:{n - 1}"
            )
    elif dev.type == "mps":
        if not torch.backends.mps.is_available():
            raise argparse.ArgumentTypeError(f"'{text}': MPS is not available on this machine (use cpu)")
    elif dev.type != "cpu":
        raise argparse.ArgumentTypeError(f"'{text}' is not supported (use cpu, cuda, cuda:N or mps)")
    return text


def surface_arg(text: str) -> str:
    from surfgrasp.artifacts import SURFACES

    if text != "auto" and text not in SURFACES:
        raise argparse.ArgumentTypeError(
            f"unknown surface '{text}': choose one of {', '.join(SURFACES)} or auto"
        )
    return text


def add_row_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--row",
        default=None,
        help="fit with a Table 3 row's settings as stage tune chose them on val "
        "(artifacts/tune/choices.json: candidate pattern, fit), e.g. headphones-rim; "
        "with --surface auto, also its surface",
    )


def check_output(path: Path | None, option: str, inputs: tuple[Path | None, ...] = ()) -> None:
    """Refuse an output path that is a folder or one of the command's input files."""
    if path is None:
        return
    if path.is_dir():
        raise CliError(f"{option} {path}: is a directory; give a file name")
    for src in inputs:
        if src is not None and path.exists() and src.exists() and path.resolve() == src.resolve():
            raise CliError(f"{option} {path}: is also an input of this command; it would be overwritten")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise CliError(f"{option} {path}: {parent} is a file, not a folder")


# -- project configuration ----------------------------------------------------------------
@dataclass
class Project:
    """The project around the current directory (or the package), as the CLI uses it."""

    root: Path | None
    transfer: TransferConfig
    sim: SimConfig
    scan: ScanConfig
    inputs: InputLimits
    auto: AutoConfig

    @property
    def models_dir(self) -> Path:
        from surfgrasp.artifacts import Workspace

        return Workspace(self.root if self.root else Path(".")).models_dir


def project_config() -> Project:
    """The project's transfer, sim and input-limit config (params.yaml), or the library
    defaults outside a project. A params.yaml that does not load is a CliError."""
    from surfgrasp.artifacts import find_root

    for start in (Path.cwd(), Path(__file__).resolve().parent):
        try:
            root = find_root(start)
        except FileNotFoundError:
            continue
        if (root / "params.yaml").is_file():
            cfg = load_params_file(root / "params.yaml")
            return Project(root, cfg.transfer, cfg.sim, cfg.sim.scan, cfg.inputs, cfg.auto)
    from surfgrasp.config.inputs import InputLimits
    from surfgrasp.sim.config import ScanConfig, SimConfig
    from surfgrasp.transfer.config import AutoConfig, TransferConfig

    return Project(None, TransferConfig(seed=0), SimConfig(), ScanConfig(), InputLimits(), AutoConfig())


def load_params_file(path: Path) -> Any:
    """params.yaml as the typed Config; CliError (one line naming the file) when it does not load
    (load_params reports bad YAML, unknown keys, wrong types and values out of range)."""
    from omegaconf.errors import OmegaConfBaseException

    from surfgrasp.config.compose import ConfigError, load_params

    hint = "regenerate it with `python -m surfgrasp.config.compose`"
    try:
        return load_params(path)
    except ConfigError as err:
        raise CliError(f"{one_line(str(err))}; {hint}") from err
    except (OmegaConfBaseException, TypeError, UnicodeDecodeError) as err:  # whatever load_params missed
        raise CliError(f"{path}: not a surfgrasp config ({one_line(str(err))}); {hint}") from err


def with_row(
    tcfg: TransferConfig, row: str | None, surface: str, root: Path | None = None
) -> tuple[TransferConfig, str]:
    """(transfer config, surface argument) for ``--row``: the row's candidate pattern and
    its surface's fitting settings as chosen on val (the ring and ``transfer.fit`` where the
    project has no artifacts/tune/choices.json), and its surface where that is ``auto``."""
    from surfgrasp.transfer.choices import Choices, chosen_config, read_choices

    if row is None:
        return tcfg, surface
    if row not in tcfg.rows:
        raise CliError(f"unknown row '{row}': choose one of {', '.join(tcfg.rows) or '(none configured)'}")
    spec = tcfg.rows[row]
    choices, location = Choices(), "ring"
    if root is not None:
        from surfgrasp.artifacts import Workspace

        ws = Workspace(Path(root))
        if ws.choices_file.is_file():
            choices = read_choices(ws.choices_file)
        locations = vars(load_params_file(ws.params_file).data.prepare.grasp_locations)
        location = locations.get(spec.families[0], "ring")
    return chosen_config(
        tcfg, choices, row, spec.surface, location
    ), spec.surface if surface == "auto" else surface


def surface_configs(
    tcfg: TransferConfig, surfaces: list[str], row: str | None, root: Path | None
) -> dict[str, TransferConfig]:
    """surface -> transfer config: with ``--row`` the row's (``with_row``), otherwise the
    ring and each surface's fitting settings as chosen on val (artifacts/tune/choices.json;
    ``transfer.fit`` where the project has none)."""
    from surfgrasp.transfer.choices import Choices, read_choices, surface_config

    if row is not None:
        return {s: tcfg for s in surfaces}
    choices = Choices()
    if root is not None:
        from surfgrasp.artifacts import Workspace

        ws = Workspace(Path(root))
        if ws.choices_file.is_file():
            choices = read_choices(ws.choices_file)
    return {s: surface_config(tcfg, choices, s) for s in surfaces}


def best_grasp(
    project: Project,
    models: dict[str, SurfaceModel],
    cloud: Any,
    tcfg: TransferConfig,
    surface: str,
    row: str | None,
    seed: int,
    device: str,
) -> tuple[Any, dict]:
    """The grasp of ``--surface`` (one model, or ``auto``'s pick among ``models``) with
    ``tcfg`` and the project's val choices -> (GraspResult, the JSON fields that say how it
    was picked: ``feasible``, ``auto_rule``, ``surfaces``)."""
    from surfgrasp.transfer.auto import transfer_best

    best = transfer_best(
        models,
        cloud,
        surface_configs(tcfg, list(models), row, project.root),
        seed,
        project.sim.pregrasp_offset_m,
        project.auto.rule,
        project.transfer.feasibility,
        load_calibration(surface, row, project.root),
        device=device,
    )
    surfaces = best.extra["surfaces"]  # every fitted surface: fit error, p_success, checks
    return best, {
        "feasible": bool(surfaces[best.surface]["feasible"]),
        "auto_rule": best.extra["auto_rule"],
        "surfaces": surfaces,
    }


def load_calibration(surface: str, row: str | None, root: Path | None) -> Calibration | None:
    """The val calibration of ``--surface auto`` (artifacts/auto/calibration.json of stage
    `auto`), or None (one surface, a ``--row``, or no such file: the raw rule then)."""
    from surfgrasp.transfer.auto import CalibrationError, read_calibration

    if surface != "auto" or row is not None or root is None:
        return None
    from surfgrasp.artifacts import Workspace

    path = Workspace(Path(root)).calibration_file
    if not path.is_file():
        return None
    try:
        return read_calibration(path)
    except (CalibrationError, ValueError) as err:
        raise CliError(f"{one_line(str(err))}; rebuild it with `dvc repro auto`") from err


def surfaces_for(arg: str) -> list[str]:
    """The surfaces to fit for a --surface value (``auto``: all)."""
    from surfgrasp.artifacts import SURFACES

    if arg == "auto":
        return list(SURFACES)
    if arg not in SURFACES:
        raise CliError(f"unknown surface '{arg}': choose one of {', '.join(SURFACES)} or auto")
    return [arg]


# -- trained models -----------------------------------------------------------------------
def check_models_dir(models_dir: Path) -> None:
    if not models_dir.is_dir():
        raise CliError(
            f"{models_dir}: model directory not found (train models with `dvc repro` or pass --models)"
        )


def load_models(
    models_dir: Path, surfaces: list[str], root: Path | None, auto: bool, quantile: float
) -> dict[str, SurfaceModel]:
    """surface -> model for each requested surface found under ``models_dir``. With ``auto``
    a surface without a trained model is skipped; a model that exists but does not load
    (truncated weights, wrong shapes, bad demo.json) is always an error naming its file."""
    from surfgrasp.artifacts import Workspace
    from surfgrasp.models.io import ModelFileError
    from surfgrasp.transfer.surface_model import ModelMissingError, load_surface_model

    check_models_dir(models_dir)
    ws = Workspace(root) if root is not None else None  # the anchors' meshes (data/meshes)
    out = {}
    for s in surfaces:
        try:
            out[s] = load_surface_model(ws, s, quantile=quantile, models_dir=models_dir)
        except ModelMissingError as err:
            if auto:
                continue
            raise CliError(str(err)) from err
        except ModelFileError as err:
            raise CliError(f"{one_line(str(err))}; retrain it with `dvc repro train`") from err
    if not out:
        raise CliError(f"{models_dir}: no trained surface model among {', '.join(surfaces)}")
    return out
