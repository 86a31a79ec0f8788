"""``cartonist generate LxWxH``: synthesize a design and write its files."""

from __future__ import annotations

from ..cli import EXIT_OK, dims_arg, formats_arg, out_dir, seed_arg, summary, write_outputs
from .export import add_render_options, add_step_options


def run(args) -> int:
    from ..exchange import FORMATS
    from ..synthesis import synthesize
    from .export import render_options

    out = out_dir(args.output)
    pattern = synthesize(args.dims, seed=args.seed)
    formats = args.formats or FORMATS
    opts = render_options(args, pattern, formats)  # checked before anything is written
    written = write_outputs(pattern, out, formats, opts)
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
    add_step_options(g)
    g.set_defaults(func=run)
