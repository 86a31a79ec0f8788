"""``cartonist pick space.ctn --efficiency 0.8 --ease 0.3 --stability 0.6 -o out/``.

Finds the design of the space nearest the target (normalized values in
[0, 1], 1 the best end of each metric), writes the same files as
``generate``, and prints target against actual; ``--json`` prints
``{target, distance, properties: {raw, normalized}, design}`` instead. Any
metric of the space can be targeted with ``--target NAME=X``; ``--weights
NAME=W,...`` weights the squared differences. ``--refine`` optimizes the
nearest topologies' parameters when the nearest design is farther than
``--refine-threshold`` (custom metrics must then be registered again with
``--metric``, as for ``cartonist space``). ``--assembly line|crash_lock|hand``
picks among the designs of that assembly class only (recorded per design in
the file; a space file of version 1 has none and is refused).

The design comes in the space's board; ``--board NAME`` / ``--caliper MM``
make the same design in another board (its dieline compensated again; the
metrics printed are then its own in that board, normalized with the space's
ranges). The OCC board audit runs on the design written (exit 1 if it fails).

``--vs STYLE`` (``rte``, ...; :mod:`cartonist.styles`) prints the pick's
metrics, material area and assembly class beside those of that standard
style made for the same box and board, and adds them to ``--json`` as ``vs``.
"""

from __future__ import annotations

import json

from cartonist.cli.args import (
    EXIT_FAILED,
    EXIT_OK,
    UsageError,
    add_board_options,
    add_render_options,
    add_step_options,
    board_from_args,
    formats_arg,
    metric_spec_arg,
    non_negative_arg,
    out_dir,
    pairs_arg,
    register_metrics,
    space_file_arg,
    target_arg,
    unit_arg,
)
from cartonist.cli.commands.space import REFINE_THRESHOLD
from cartonist.cli.output import report_written, write_outputs

#: metrics with their own flag
FLAGS = ("efficiency", "ease", "stability", "weakest", "sheet_yield")
#: the assembly classes (cartonist.checks.assembly.KINDS, repeated so that the parser imports nothing heavy;
#: a test keeps them equal)
ASSEMBLY_CHOICES = ("line", "crash_lock", "hand")


def vs_style_arg(text: str) -> str:
    """A standard style's name (:data:`cartonist.styles.STYLES`)."""
    import argparse

    from cartonist.styles import STYLES

    if text not in STYLES:
        raise argparse.ArgumentTypeError(f"unknown style {text!r}; expected one of {', '.join(STYLES)}")
    return text


def gather_targets(args) -> dict[str, float]:
    """The targets of ``--efficiency`` ... ``--weakest`` and every ``--target NAME=X``."""
    target = {name: getattr(args, name) for name in FLAGS if getattr(args, name) is not None}
    for name, v in args.target:
        if name in target:
            raise UsageError(f"target {name} given twice")
        target[name] = v
    return target


def check_weights(weights, target) -> None:
    """``--weights`` only for targeted metrics."""
    if weights is not None:
        extra = [n for n in weights if n not in target]
        if extra:
            raise UsageError(f"--weights: {', '.join(extra)} has no target")


def add_target_options(group, what: str) -> None:
    """The target flags, shared with ``fit``; ``what`` says where the metrics come from."""
    group.add_argument("--efficiency", type=unit_arg, default=None, metavar="X", help="material efficiency target")
    group.add_argument("--ease", type=unit_arg, default=None, metavar="X", help="folding ease target")
    group.add_argument("--stability", type=unit_arg, default=None, metavar="X",
                       help="stability (overlap area) target")
    group.add_argument("--weakest", type=unit_arg, default=None, metavar="X",
                       help="weakest-mechanism stability target")
    group.add_argument("--sheet-yield", dest="sheet_yield", type=unit_arg, default=None, metavar="X",
                       help="press-sheet yield target (a space built with --metrics ...,sheet_yield)")
    group.add_argument("--target", action="append", type=target_arg, default=[], metavar="NAME=X",
                       help=f"target of any metric {what} (repeatable)")
    group.add_argument("--weights", type=pairs_arg(non_negative_arg, "--weights"), default=None,
                       metavar="NAME=W,...", help="weights of the targeted metrics (default 1 each)")


def run(args) -> int:
    from cartonist.cli.output import render_options
    from cartonist.exchange import FORMATS
    from cartonist.space.space import DesignSpace

    out = out_dir(args.output)
    target = gather_targets(args)
    if not target:
        raise UsageError("give at least one target: --efficiency X, --ease X, --stability X or --target NAME=X")
    register_metrics(args.metric)
    space = DesignSpace.load(args.space)
    unknown = [n for n in target if n not in space.metric_names]
    if unknown:
        raise UsageError(f"{args.space} has no metric {', '.join(unknown)}; it has {', '.join(space.metric_names)}")
    check_weights(args.weights, target)
    if args.weights is not None:
        if not any(w > 0 for w in args.weights.values()):
            raise UsageError("--weights: at least one weight must be positive")
    match = space.query(target, args.weights, k=1, refine=args.refine, threshold=args.refine_threshold,
                        assembly=args.assembly)[0]
    pattern = match.pattern
    board = board_from_args(args, fallback=space.board)
    actual = None  # the metrics of the design in another board than the space's
    if board != pattern.design.board:
        from cartonist.checks.metrics import evaluate
        from cartonist.layout.build import build_pattern

        pattern = build_pattern(space.design_in(match.index, board) if not match.refined
                                else pattern.design.with_board(board))
        raw = evaluate(pattern, space.metric_names, space.ease_weights)
        actual = (raw, space.normalize_raw(raw))
    formats = args.formats or FORMATS
    opts = render_options(args, pattern, formats)
    written = write_outputs(pattern, out, formats, opts)
    vs = None
    if args.vs is not None:
        from cartonist.styles.compare import compare_to_style

        vs = compare_to_style(pattern, args.vs, space.metric_names, space.ease_weights, space.normalize_raw)
    if args.json:
        doc = match.to_dict()
        if vs is not None:
            doc["vs"] = vs
        if actual is not None:
            doc["design"] = json.loads(pattern.design.to_json())
            doc["in_board"] = {"board": board.to_dict(), "raw": actual[0], "normalized": actual[1]}
        print(json.dumps(doc, indent=2))
        from cartonist.cli.output import board_report

        return EXIT_OK if not board_report(pattern) else EXIT_FAILED
    what = (f"refined from design {match.source}" if match.refined
            else f"design {match.index} of {len(space)} (standard style {match.style})" if match.style is not None
            else f"design {match.index} of {len(space)} (seed {match.design.seed})")
    kind = f", assembly {space.assembly(match.index)}" if not match.refined and space.has_assembly else ""
    print(f"{what} in {args.space}: distance {match.distance:.4g} to the target{kind}")
    if actual is not None:
        print(f"  made in board {board.describe()} (the space is in {space.board.describe()}); actual is this "
              "design's in that board")
    norm, raw = (match.normalized, match.raw) if actual is None else (actual[1], actual[0])
    print(f"  {'metric':<12} {'target':>8} {'actual':>8}   raw")
    for name in space.metric_names:
        t = f"{target[name]:.3f}" if name in target else "-"
        print(f"  {name:<12} {t:>8} {norm[name]:>8.3f}   {raw[name]:.6g}")
    if vs is not None:
        from cartonist.styles.compare import comparison_lines

        print("\n".join(comparison_lines(vs)))
    return report_written(pattern, written)


def register(sub) -> None:
    p = sub.add_parser("pick", help="write the design of a space nearest target properties",
                       description="Find the design of a .ctn space nearest the target properties (normalized to "
                                   "[0, 1], 1 = best) and write its files like generate.")
    p.add_argument("space", type=space_file_arg, help="a .ctn file from `cartonist space`")
    add_target_options(p, "of the space")
    p.add_argument("--refine", action="store_true",
                   help="optimize the nearest topologies' parameters when the nearest design is far")
    p.add_argument("--refine-threshold", type=non_negative_arg, default=REFINE_THRESHOLD, metavar="D",
                   help=f"refine only when the nearest design is farther than D (default {REFINE_THRESHOLD})")
    p.add_argument("--metric", action="append", type=metric_spec_arg, default=[], metavar="NAME=MODULE:FUNC[:min]",
                   help="register a custom metric (needed by --refine for spaces that use one)")
    p.add_argument("--assembly", choices=ASSEMBLY_CHOICES, default=None,
                   help="pick only among designs of this assembly class: line (straight-line gluer), crash_lock, "
                        "hand")
    p.add_argument("--vs", type=vs_style_arg, default=None, metavar="STYLE",
                   help="compare the pick with a standard style for the same box (rte, ste, ...)")
    p.add_argument("-o", "--output", default="out", help="output folder (default out/)")
    p.add_argument("--formats", type=formats_arg, default=None, help="comma-separated formats (default: all)")
    add_board_options(p, "the space's board")
    add_render_options(p)
    add_step_options(p)
    p.add_argument("--json", action="store_true", help="print target, distance, properties and design as JSON")
    p.set_defaults(func=run)
