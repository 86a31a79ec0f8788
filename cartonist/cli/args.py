"""Argument types and option groups shared by the subcommands, and the usage error.

Every type checks its text strictly (plain numbers only, see
:func:`cartonist.model.box.parse_number`) and raises
``argparse.ArgumentTypeError`` with a one-line message; :class:`UsageError`
is what a command raises for input it refuses (exit code 2).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from cartonist.errors import CartonistError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(CartonistError):
    """Bad input from the command line: exit 2 with a one-line message."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        raise UsageError(message)


# -- argument types shared by subcommands ------------------------------------
def dims_arg(text: str):
    """argparse type for ``LxWxH``."""
    from cartonist.model.box import parse_dims

    try:
        return parse_dims(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def seed_arg(text: str) -> int:
    from cartonist.model.box import parse_integer

    try:
        v = parse_integer(text, "seed")
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text!r}") from None
    if v < 0 or v >= 2**63:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer below 2^63, got {text!r}")
    return v


def formats_arg(text: str) -> tuple[str, ...]:
    from cartonist.exchange import FORMATS

    items = tuple(dict.fromkeys(t.strip().lower() for t in text.split(",") if t.strip()))
    bad = [t for t in items if t not in FORMATS]
    if bad or not items:
        raise argparse.ArgumentTypeError(f"unknown format(s) {', '.join(bad) or repr(text)}; choose from {','.join(FORMATS)}")
    return items


def out_dir(path: str) -> Path:
    """Validate an output folder argument (it may not exist yet)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"output path {p} exists and is not a folder")
    return p


def prepare_dir(p: Path) -> None:
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"cannot create output folder {p}: {e.strerror or e}") from None


_NAME = re.compile(r"^[a-z][a-z0-9_]{0,39}$")


# -- argument types shared by space, pick and table ---------------------------
def unit_arg(text: str) -> float:
    """A normalized target: a finite number in [0, 1]."""
    from cartonist.model.box import parse_number

    try:
        v = parse_number(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"target must be a number in [0, 1], got {text!r}") from None
    if not math.isfinite(v) or not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"target must be a finite number in [0, 1], got {text!r}")
    return v


def non_negative_arg(text: str, what: str = "the value") -> float:
    """argparse type: a finite number >= 0 (``what`` names it in the message)."""
    from cartonist.model.box import parse_number

    try:
        v = parse_number(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{what} must be a finite number >= 0, got {text!r}")
    return v


def positive_int_arg(text: str) -> int:
    from cartonist.model.box import parse_integer

    try:
        v = parse_integer(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def samples_arg(text: str) -> int:
    from cartonist.space.space import MAX_SAMPLES

    v = positive_int_arg(text)
    if v > MAX_SAMPLES:
        raise argparse.ArgumentTypeError(f"at most {MAX_SAMPLES} samples, got {text!r}")
    return v


def workers_arg(text: str) -> int:
    v = positive_int_arg(text)
    if v > 256:
        raise argparse.ArgumentTypeError(f"at most 256 workers, got {text!r}")
    return v


def name_arg(text: str) -> str:
    name = text.strip()
    if not _NAME.match(name):
        raise argparse.ArgumentTypeError(f"metric names are lower-case letters, digits and _, got {text!r}")
    return name


def names_arg(text: str) -> list[str]:
    """Comma-separated metric names, at least one, none twice."""
    names = [name_arg(x) for x in text.split(",") if x.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected at least one metric name")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"metric names repeat: {text!r}")
    return names


def openings_arg(text: str) -> tuple[str, ...]:
    """Comma-separated opening mechanism types for synthesis to draw among (``--openings``)."""
    from cartonist.mechanisms import opening_types

    names = tuple(x.strip() for x in text.split(",") if x.strip())
    if not names:
        raise argparse.ArgumentTypeError("expected at least one opening mechanism type")
    bad = [n for n in names if n not in opening_types()]
    if bad:
        raise argparse.ArgumentTypeError(f"not an opening mechanism: {', '.join(bad)}; expected any of "
                                         f"{', '.join(opening_types())}")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"opening types repeat: {text!r}")
    return names


def add_openings_option(parser) -> None:
    """``--openings``: the opening mechanisms synthesis draws among."""
    parser.add_argument("--openings", type=openings_arg, default=None, metavar="TYPE,...",
                        help="opening mechanisms synthesis draws among (default: those registered for synthesis, "
                             "tuck_and_tongue,lock_123; add crash_lock_bottom to let an auto-lock bottom in "
                             "where it fits)")


def pair_arg(text: str, value_type, what: str) -> tuple[str, float]:
    if text.count("=") != 1:
        raise argparse.ArgumentTypeError(f"{what} must be NAME=VALUE, got {text!r}")
    name, value = text.split("=")
    return name_arg(name), value_type(value.strip())


def target_arg(text: str) -> tuple[str, float]:
    """``NAME=X`` with X in [0, 1]."""
    return pair_arg(text, unit_arg, "--target")


def pairs_arg(value_type, what: str):
    """Comma-separated ``NAME=VALUE`` pairs, each name once."""
    def parse(text: str) -> dict[str, float]:
        out: dict[str, float] = {}
        items = [t for t in text.split(",") if t.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"{what} must be NAME=VALUE[,NAME=VALUE...], got {text!r}")
        for item in items:
            k, v = pair_arg(item.strip(), value_type, what)
            if k in out:
                raise argparse.ArgumentTypeError(f"{what}: {k} given twice")
            out[k] = v
        return out
    return parse


def kind_weight_arg(text: str) -> tuple[str, float]:
    """``KIND=W``: a folding-ease weight."""
    from cartonist.mechanisms import fold_kinds

    if text.count("=") != 1:
        raise argparse.ArgumentTypeError(f"--ease-weight must be KIND=W, got {text!r}")
    kind, value = (t.strip() for t in text.split("="))
    if kind not in fold_kinds():
        raise argparse.ArgumentTypeError(f"unknown folding step kind {kind!r}; choose from {', '.join(fold_kinds())}")
    return kind, non_negative_arg(value)


def ease_weight_help() -> str:
    """The --ease-weight help, naming every folding step kind of the registry."""
    from cartonist.mechanisms import fold_kinds

    return f"folding-ease weight of a step kind: {', '.join(fold_kinds())} (default 1; repeatable)"


def metric_spec_arg(text: str) -> tuple[str, str, bool]:
    """``NAME=MODULE:FUNCTION[:min]`` (not imported yet)."""
    if text.count("=") != 1:
        raise argparse.ArgumentTypeError(f"--metric must be NAME=MODULE:FUNCTION[:min], got {text!r}")
    name, spec = text.split("=")
    name = name_arg(name)
    if name.endswith("_norm"):
        raise argparse.ArgumentTypeError(f"metric names may not end in _norm, got {name!r}")
    parts = spec.strip().split(":")
    higher = True
    if len(parts) == 3 and parts[2] in ("min", "max"):
        higher = parts[2] == "max"
        parts = parts[:2]
    if len(parts) != 2 or not re.fullmatch(r"[A-Za-z_][\w.]*", parts[0]) or not re.fullmatch(r"[A-Za-z_]\w*", parts[1]):
        raise argparse.ArgumentTypeError(f"--metric must be NAME=MODULE:FUNCTION[:min], got {text!r}")
    return name, f"{parts[0]}:{parts[1]}", higher


def register_metrics(specs) -> list[str]:
    """Register ``--metric`` specs; the names, in order."""
    from cartonist.checks.metrics import get_metric, register_metric

    names = []
    for name, path, higher in specs:
        if name in names:
            raise UsageError(f"--metric {name} given twice")
        try:
            existing = get_metric(name)
        except ValueError:
            existing = None
        if existing is not None:
            if existing.path != path or existing.higher_is_better != higher:
                raise UsageError(f"--metric {name}: a metric of that name is already registered")
        else:
            try:
                register_metric(name, path, higher_is_better=higher, description=f"{path} (user metric)")
            except ValueError as e:
                raise UsageError(f"--metric {name}: {e}") from None
        names.append(name)
    return names


def space_file_arg(text: str) -> str:
    """A space file that exists and can be read (its content is checked on load)."""
    from pathlib import Path

    from cartonist.exchange.inputs import InputFileError, check_readable_file

    p = Path(text)
    if not text.strip():
        raise argparse.ArgumentTypeError("empty space file name")
    if not p.exists():
        raise argparse.ArgumentTypeError(f"space file {p} does not exist")
    try:
        check_readable_file(p, None, "space")
    except InputFileError as e:
        raise argparse.ArgumentTypeError(f"space file {e}") from None
    return text


def layers_arg(text: str):
    """argparse type for ``--layers``: a preset name or a .toml/.json file."""
    from cartonist.exchange.layers import load_layers

    try:
        return load_layers(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def paper_arg(text: str) -> str:
    """argparse type for ``--paper``."""
    from cartonist.exchange.pdf import PAPERS

    key = text.strip().lower()
    if key not in PAPERS:
        raise argparse.ArgumentTypeError(f"unknown paper {text!r}; choose from {', '.join(PAPERS)}")
    return key


def add_render_options(parser) -> None:
    """``--layers`` and ``--paper``, shared with ``generate``."""
    parser.add_argument("--layers", type=layers_arg, default=None, metavar="MAP",
                        help="layer map: 'default', 'inventor', or a .toml/.json file")
    parser.add_argument("--paper", type=paper_arg, default=None, metavar="PAPER",
                        help="PDF page: fit (one page, the default), a4 or letter (tiled)")


def fold_at_arg(text: str) -> float:
    """argparse type for ``--fold-at`` (its upper bound is checked against the design)."""
    return non_negative_arg(text, "fold time")


def removed_thickness_arg(text: str) -> float:
    """``--thickness`` is gone: the board is part of the design (``--caliper``)."""
    raise argparse.ArgumentTypeError("was replaced by --caliper MM: the board is part of the design now and "
                                     "the whole dieline is compensated for it (e.g. --caliper 0.5)")


def caliper_arg(text: str) -> float:
    """argparse type for ``--caliper``: a board thickness in mm."""
    from cartonist.model.board import MAX_CALIPER

    v = non_negative_arg(text, "caliper")
    if v > MAX_CALIPER:
        raise argparse.ArgumentTypeError(f"caliper must be at most {MAX_CALIPER:g} mm, got {text!r}")
    return v


def board_arg(text: str) -> str:
    """argparse type for ``--board``: a preset name."""
    from cartonist.model.board import PRESETS

    key = text.strip().lower()
    if key not in PRESETS:
        raise argparse.ArgumentTypeError(f"unknown board {text!r}; choose from {', '.join(PRESETS)}")
    return key


def add_board_options(parser, default_help: str = "a common folding boxboard, fbb, 0.45 mm") -> None:
    """``--caliper`` and ``--board``, on every command that makes or writes designs."""
    parser.add_argument("--caliper", type=caliper_arg, default=None, metavar="MM",
                        help=f"board thickness in mm; 0 is the zero-thickness model (default: {default_help})")
    parser.add_argument("--board", type=board_arg, default=None, metavar="NAME",
                        help="a named board: fbb-light, fbb, fbb-heavy, e-flute, b-flute or zero "
                             "(--caliper overrides its thickness)")
    parser.add_argument("--thickness", type=removed_thickness_arg, default=None, help=argparse.SUPPRESS)


def board_from_args(args, fallback=None):
    """The board ``args`` ask for, or ``fallback`` (None: the default board) when they name none."""
    from cartonist.model.board import as_board

    if args.caliper is None and args.board is None:
        return fallback if fallback is not None else as_board(None)
    return as_board(args.board if args.board is not None else fallback, caliper=args.caliper)


def add_step_options(parser) -> None:
    """``--fold-at`` for the STEP file, shared by every command that writes one."""
    parser.add_argument("--fold-at", type=fold_at_arg, default=None, metavar="T",
                        help="folded.step at fold time T, from 0 (flat) to the number of steps (default: closed)")


def output_path(text: str, flag: str) -> Path:
    """Check that ``text`` names a file that can be created in an existing folder."""
    from cartonist.exchange.atomic import check_output_file

    if not text or not text.strip():
        raise UsageError(f"{flag}: empty file name")
    try:
        return check_output_file(text)
    except ValueError as e:
        raise UsageError(f"{flag}: {e}") from None



# -- where the work runs: local processes, a private Dask cluster, or a running one ----------
def scheduler_arg(text: str) -> str:
    """argparse type for ``--scheduler``: ``tcp://HOST:PORT`` (checked, not connected to yet)."""
    from cartonist.scale.cluster import parse_scheduler_address

    try:
        parse_scheduler_address(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def add_cluster_options(parser) -> None:
    """``--processes N`` (local processes, the default), ``--workers N`` (a private
    Dask LocalCluster) or ``--scheduler tcp://HOST:PORT`` (a running Dask cluster)."""
    g = parser.add_argument_group("where the work runs (one of; default: local processes, one per core)")
    x = g.add_mutually_exclusive_group()
    x.add_argument("--processes", type=workers_arg, default=None, metavar="N",
                   help="local worker processes (default: every core; 1 runs everything in this process)")
    x.add_argument("--workers", type=workers_arg, default=None, metavar="N",
                   help="start a private Dask LocalCluster of N single-threaded worker processes on 127.0.0.1")
    x.add_argument("--scheduler", type=scheduler_arg, default=None, metavar="tcp://HOST:PORT",
                   help="run on the Dask cluster of this running scheduler (`dask scheduler`, `dask worker`)")


def cluster_executor(args):
    """The :class:`cartonist.scale.executor.Executor` of ``--workers`` or ``--scheduler``, or None.

    Raises:
        ClusterError: (a CartonistError) a scheduler that cannot be reached, a
            local cluster that does not start.
    """
    if args.scheduler is None and args.workers is None:
        return None
    from cartonist.scale.executor import Executor

    if args.scheduler is not None:
        return Executor(scheduler=args.scheduler)
    return Executor(args.workers, cluster="local-dask")
