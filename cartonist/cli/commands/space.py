"""``cartonist space LxWxH -n N -o space.ctn``: sample a design space.

Runs :meth:`cartonist.space.space.DesignSpace.build` on every core with a progress
bar on stderr, then prints a summary. The build is resumable: Ctrl-C (or a
kill) keeps every finished chunk in ``space.ctn.partial``, and the same
command continues it; on a finished file with a larger ``-n`` it extends it.

Where the chunks run: local processes (``--processes N``, default one per
core), a private Dask cluster (``--workers N``) or a running one
(``--scheduler tcp://HOST:PORT``). Results always come back here, and only
this process writes the file.

Every design is synthesized in the board of ``--board NAME`` / ``--caliper MM``
(default: a common folding boxboard), which the file records: continuing or
extending a file in another board is refused unless ``--overwrite``.

Custom metrics: ``--metric NAME=MODULE:FUNCTION`` registers ``FUNCTION``
(``pattern -> float``, higher is better; append ``:min`` when lower is
better) and adds it to the space's metrics. This module also holds the
argument types that ``pick`` and ``table`` share.
"""

from __future__ import annotations

import sys
import time

from cartonist.cli.args import (
    EXIT_OK,
    UsageError,
    add_board_options,
    add_cluster_options,
    add_openings_option,
    board_from_args,
    cluster_executor,
    dims_arg,
    ease_weight_help,
    kind_weight_arg,
    metric_spec_arg,
    names_arg,
    non_negative_arg,
    positive_int_arg,
    register_metrics,
    samples_arg,
    seed_arg,
)


# -- the command ----------------------------------------------------------------
def run(args) -> int:
    from cartonist.checks.metrics import DEFAULT_METRICS
    from cartonist.cli.args import output_path
    from cartonist.space.space import DesignSpace

    out = output_path(args.output, "-o")
    custom = register_metrics(args.metric)
    if args.metrics is not None:
        names = list(args.metrics)
    else:
        names = list(DEFAULT_METRICS) + [n for n in custom if n not in DEFAULT_METRICS]
    weights = {}
    for kind, w in args.ease_weight:
        if kind in weights:
            raise UsageError(f"--ease-weight {kind} given twice")
        weights[kind] = w
    t0 = time.perf_counter()
    executor = cluster_executor(args)  # None: the local pool of --processes
    try:
        space = DesignSpace.build(args.dims, n=args.samples, seed=args.seed,
                                  workers=args.processes if executor is None else None, path=out,
                                  progress=not args.no_progress, metrics=names, ease_weights=weights or None,
                                  metric_threshold=args.threshold, geometry_threshold=args.geometry_threshold,
                                  chunk=args.chunk, overwrite=args.overwrite, executor=executor,
                                  board=board_from_args(args), openings=args.openings)
    except KeyboardInterrupt:
        print(f"cartonist: interrupted; finished samples are kept in {out}.partial: "
              f"run the same command again to continue", file=sys.stderr)
        return 130
    finally:
        if executor is not None:
            executor.close()
    elapsed = time.perf_counter() - t0
    print(space.summary())
    size = out.stat().st_size
    print(f"  wrote {out} ({size / 1e6:.1f} MB) in {elapsed:.1f} s")
    return EXIT_OK


#: the library's defaults (cartonist.space.space, cartonist.space.refine), repeated so
#: that building the parser imports nothing heavy; a test keeps them equal
METRIC_THRESHOLD, GEOMETRY_THRESHOLD, REFINE_THRESHOLD = 0.01, 0.05, 0.01


def register(sub) -> None:
    s = sub.add_parser("space", help="sample a design space for a box into a .ctn file",
                       description="Sample designs for a box on every core, evaluate their metrics, keep the "
                                   "accepted ones (paper, section 3.3) and write them to a .ctn file. "
                                   "Interrupted builds continue when run again.")
    s.add_argument("dims", type=dims_arg, metavar="LxWxH", help="inside dimensions in mm, e.g. 120x80x50")
    s.add_argument("-n", "--samples", type=samples_arg, default=10_000, help="samples to draw (default 10000)")
    s.add_argument("-o", "--output", default="space.ctn", help="space file to write (default space.ctn)")
    s.add_argument("--seed", type=seed_arg, default=0, help="first seed; samples use seed .. seed+n-1 (default 0)")
    s.add_argument("--metrics", type=names_arg, default=None, metavar="A,B,...",
                   help="metrics to record (default: efficiency,ease,stability and every --metric)")
    s.add_argument("--metric", action="append", type=metric_spec_arg, default=[], metavar="NAME=MODULE:FUNC[:min]",
                   help="register a custom metric pattern -> float (repeatable)")
    s.add_argument("--ease-weight", action="append", type=kind_weight_arg, default=[], metavar="KIND=W",
                   help=ease_weight_help())
    s.add_argument("--threshold", type=non_negative_arg, default=METRIC_THRESHOLD, metavar="D",
                   help=f"acceptance: normalized metric distance of a duplicate (default {METRIC_THRESHOLD})")
    s.add_argument("--geometry-threshold", type=non_negative_arg, default=GEOMETRY_THRESHOLD, metavar="G",
                   help=f"acceptance: RMS scaled-parameter distance of similar geometry (default {GEOMETRY_THRESHOLD})")
    s.add_argument("--chunk", type=positive_int_arg, default=None, metavar="K",
                   help="seeds per worker task; each finished task is saved (default: up to 50)")
    add_board_options(s)
    add_openings_option(s)
    s.add_argument("--overwrite", action="store_true", help="replace a file built with other options")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_cluster_options(s)
    s.set_defaults(func=run)
