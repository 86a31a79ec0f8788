"""``cartonist generate LxWxH``: synthesize a design and write its files.

``--style NAME`` makes a standard style instead (:mod:`cartonist.styles`);
``--style list`` prints the styles with their ECMA-style codes."""

from __future__ import annotations

import argparse

from cartonist.cli.args import (
    UsageError,
    add_board_options,
    add_openings_option,
    add_render_options,
    add_step_options,
    board_from_args,
    dims_arg,
    formats_arg,
    out_dir,
    seed_arg,
)
from cartonist.cli.output import report_written, write_outputs


def style_arg(text: str) -> str:
    """A style name or ``list``."""
    from cartonist.styles import STYLES

    if text != "list" and text not in STYLES:
        raise argparse.ArgumentTypeError(f"unknown style {text!r}; expected list or one of {', '.join(STYLES)}")
    return text


def run(args) -> int:
    from cartonist.cli.output import render_options
    from cartonist.exchange import FORMATS
    from cartonist.make.synthesis import synthesize

    if args.style == "list":
        from cartonist.styles import style_table

        for name, code, label in style_table():
            print(f"{name:<14} {code:<13} {label}")
        return 0
    if args.dims is None:
        raise UsageError("generate needs a box size LxWxH (or --style list)")
    out = out_dir(args.output)
    if args.style is not None:
        from cartonist.styles import style_pattern

        if args.seed is not None or args.lap != "inside" or args.openings is not None:
            raise UsageError("--seed, --lap and --openings choose a synthesized design; a --style is made by its "
                             "house rules (its joint laps inside)")
        pattern = style_pattern(args.style, args.dims, board_from_args(args))
    else:
        pattern = synthesize(args.dims, seed=0 if args.seed is None else args.seed, board=board_from_args(args),
                             lap=args.lap, openings=args.openings)
    formats = args.formats or FORMATS
    opts = render_options(args, pattern, formats)  # checked before anything is written
    written = write_outputs(pattern, out, formats, opts)
    return report_written(pattern, written)


def register(sub) -> None:
    g = sub.add_parser("generate", help="synthesize a design for a box and write its files")
    g.add_argument("dims", type=dims_arg, metavar="LxWxH", nargs="?", default=None,
                   help="inside dimensions in mm, e.g. 120x80x50")
    g.add_argument("--seed", type=seed_arg, default=None, help="random seed (default 0)")
    g.add_argument("-o", "--output", default="out", help="output folder (default out/)")
    g.add_argument("--formats", type=formats_arg, default=None, help="comma-separated formats (default: all)")
    g.add_argument("--lap", choices=("inside", "outside"), default="inside",
                   help="where glue tabs lap on the face they glue to (default inside: a manufacturer's joint)")
    g.add_argument("--style", type=style_arg, default=None, metavar="NAME",
                   help="a standard style instead of a synthesized design (rte, ste, ...); 'list' lists them")
    add_openings_option(g)
    add_board_options(g)
    add_render_options(g)
    add_step_options(g)
    g.set_defaults(func=run)
