"""``cartonist generate LxWxH``: synthesize a design and write its files."""

from __future__ import annotations

from ..cli import EXIT_OK, dims_arg, formats_arg, out_dir, seed_arg, summary, write_outputs
from .export import add_render_options


def _non_negative(text: str, what: str) -> float:
    import argparse
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{what} must be a finite number >= 0, got {text!r}")
    return v


def fold_at_arg(text: str) -> float:
    """argparse type for ``--fold-at`` (its upper bound is checked after synthesis)."""
    return _non_negative(text, "fold time")


def thickness_arg(text: str) -> float:
    """argparse type for ``--thickness`` (its upper bound is checked after synthesis)."""
    return _non_negative(text, "thickness")


def run(args) -> int:
    from ..exchange import FORMATS, options_for
    from ..exchange.step import step_options
    from ..synthesis import synthesize
    from .export import render_options

    out = out_dir(args.output)
    pattern = synthesize(args.dims, seed=args.seed)
    formats = args.formats or FORMATS
    opts = render_options(args)
    opts.update(step_options(pattern, args.fold_at, args.thickness))  # checked before anything is written
    written = write_outputs(pattern, out, formats, **{f: options_for(f, opts) for f in formats})
    print(summary(pattern))
    print("  wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def register(sub) -> None:
    g = sub.add_parser("generate", help="synthesize a design for a box and write its files")
    g.add_argument("dims", type=dims_arg, metavar="LxWxH", help="inside dimensions in mm, e.g. 120x80x50")
    g.add_argument("--seed", type=seed_arg, default=0, help="random seed (default 0)")
    g.add_argument("-o", "--output", default="out", help="output folder (default out/)")
    g.add_argument("--formats", type=formats_arg, default=None, help="comma-separated formats (default: all)")
    add_render_options(g)
    g.add_argument("--fold-at", type=fold_at_arg, default=None, metavar="T",
                   help="folded.step at fold time T, from 0 (flat) to the number of steps (default: closed)")
    g.add_argument("--thickness", type=thickness_arg, default=0.0, metavar="MM",
                   help="STEP panels as solids of this board thickness, inside each panel (default 0: faces)")
    g.set_defaults(func=run)
