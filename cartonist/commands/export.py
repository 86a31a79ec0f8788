"""``cartonist export design.json --dxf F --svg F --pdf F ...``: write chosen files.

There is one ``--FORMAT FILE`` flag per format in the registry
(:data:`cartonist.exchange.FORMATS`), so a newly registered format gets its
flag here without a change. ``--layers`` (a preset or a TOML/JSON layer map)
and ``--paper`` (PDF page layout) go to every renderer that takes them.

Every path is checked before anything is rendered, every file is rendered
before any is written, and then all are put in place together through
temporary files: a bad path, an unreadable design or a failed write ends with
one line on stderr, exit code 2, and no file written or changed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli import EXIT_OK, UsageError, write_files
from .space import non_negative_arg


def layers_arg(text: str):
    """argparse type for ``--layers``: a preset name or a .toml/.json file."""
    from ..exchange.layers import load_layers

    try:
        return load_layers(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def paper_arg(text: str) -> str:
    """argparse type for ``--paper``."""
    from ..exchange.pdf import PAPERS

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


def thickness_arg(text: str) -> float:
    """argparse type for ``--thickness`` (its upper bound is checked against the design)."""
    return non_negative_arg(text, "thickness")


def add_step_options(parser) -> None:
    """``--fold-at`` and ``--thickness`` for the STEP file, shared by every command that writes one."""
    parser.add_argument("--fold-at", type=fold_at_arg, default=None, metavar="T",
                        help="folded.step at fold time T, from 0 (flat) to the number of steps (default: closed)")
    parser.add_argument("--thickness", type=thickness_arg, default=0.0, metavar="MM",
                        help="STEP panels as solids of this board thickness, inside each panel (default 0: faces)")


def render_options(args, pattern=None, formats=()) -> dict:
    """The renderer options of ``args``; with ``pattern``, the STEP ones too,
    checked against it (a fold time past its last step, a board too thick)
    before anything is written. ``--fold-at`` or ``--thickness`` without
    a STEP file among ``formats`` (a format whose renderer takes them) is a
    usage error: they would change nothing."""
    from ..exchange import accepts

    opts = {"layers": args.layers, "paper": args.paper}
    fold_at, thickness = args.fold_at, args.thickness
    if fold_at is not None and not any(accepts(f, "fold_at") for f in formats):
        raise UsageError("--fold-at shapes the folded STEP file, which is not among the outputs")
    if thickness and not any(accepts(f, "thickness") for f in formats):
        raise UsageError("--thickness shapes the STEP files, none of which is among the outputs")
    if pattern is not None:
        from ..exchange.step import step_options

        opts.update(step_options(pattern, fold_at, thickness))
    return opts


def output_path(text: str, flag: str) -> Path:
    """Check that ``text`` names a file that can be created in an existing folder."""
    from ..atomic import check_output_file

    if not text or not text.strip():
        raise UsageError(f"{flag}: empty file name")
    try:
        return check_output_file(text)
    except ValueError as e:
        raise UsageError(f"{flag}: {e}") from None


def run(args) -> int:
    from ..design import load_design
    from ..exchange import FORMATS, options_for, render, suffix_problem
    from ..pattern import build_pattern

    targets: dict[str, Path] = {}
    seen: dict[Path, str] = {}
    design_file = Path(args.design).resolve()
    for fmt in FORMATS:
        text = getattr(args, f"file_{fmt}", None)
        if text is None:
            continue
        p = output_path(text, f"--{fmt}")
        problem = suffix_problem(fmt, p)
        if problem:
            raise UsageError(f"--{fmt}: {problem}")
        key = p.resolve()
        if key in seen:
            raise UsageError(f"--{seen[key]} and --{fmt} both write {p}")
        if key == design_file:
            raise UsageError(f"--{fmt}: {p} is the design file itself")
        seen[key] = fmt
        targets[fmt] = p
    if not targets:
        raise UsageError("nothing to export: give at least one of " + ", ".join(f"--{f} FILE" for f in FORMATS))

    pattern = build_pattern(load_design(args.design))
    opts = render_options(args, pattern, targets)
    payload = {path: render(fmt, pattern, **options_for(fmt, opts)) for fmt, path in targets.items()}
    write_files(payload)
    print("wrote " + ", ".join(str(p) for p in payload))
    return EXIT_OK


def register(sub) -> None:
    from ..exchange import FORMATS  # the registry only; no format module is imported

    e = sub.add_parser("export", help="write a design.json's dieline in chosen formats",
                       description="Write the dieline of a design.json in the formats given, each to its own file.")
    e.add_argument("design", help="path to design.json")
    for fmt in FORMATS:
        e.add_argument(f"--{fmt}", metavar="FILE", dest=f"file_{fmt}", default=None,
                       help=f"write the {fmt.upper()} file to FILE")
    add_render_options(e)
    add_step_options(e)
    e.set_defaults(func=run)
