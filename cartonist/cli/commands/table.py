"""``cartonist table space.ctn``: the designs of a space as CSV on stdout.

One row per design: ``id`` (its index in the space), ``seed``, ``net``,
``mechanisms`` (the mechanism types in design order, ``;``-separated),
``assembly`` (its assembly class, ``line``, ``crash_lock`` or ``hand``, as the
file records it; empty for a space file of version 1, which has none),
``style`` (the standard style its structure is, :func:`cartonist.styles.style_of`,
or empty), ``standard`` (the name of a standard style the space holds for
comparison, :attr:`~cartonist.space.space.DesignSpace.standards`; empty for a
sampled design, and its seed is empty), then
every metric raw, then every metric normalized (``NAME_norm``). Floats are
written in full precision.

The designs are streamed from the file a block at a time and written as
they come; only the space's compact index (seeds and metrics, cached next to
the file, see :meth:`cartonist.space.space.DesignSpace.load`) is held, so a
million-design space prints in bounded memory.
"""

from __future__ import annotations

import csv
import json
import sys

from cartonist.cli.args import EXIT_OK, space_file_arg

#: rows of metrics turned into Python floats at a time
BLOCK = 4096


def run(args) -> int:
    from cartonist.space.file import ASSEMBLY_KINDS
    from cartonist.space.space import DesignSpace

    space = DesignSpace.load(args.space)
    names = space.metric_names
    w = csv.writer(sys.stdout, lineterminator="\n")
    from cartonist.styles import style_of

    w.writerow(["id", "seed", "net", "mechanisms", "assembly", "style", "standard", *names,
                *(f"{n}_norm" for n in names)])
    raw: list[list[float]] = []
    norm: list[list[float]] = []
    kinds: list[int] = []
    labels = (*ASSEMBLY_KINDS, "")  # code -1 (not recorded) is the last
    for i, _, text in space.design_jsons():  # checked on load; streamed in seed order
        if i % BLOCK == 0:
            raw, norm = space.raw[i:i + BLOCK].tolist(), space.normalized[i:i + BLOCK].tolist()
            kinds = space.assembly_codes[i:i + BLOCK].tolist()
        d = json.loads(text)
        w.writerow([i, d["seed"], d["net"], ";".join(m["type"] for m in d["mechanisms"]), labels[kinds[i % BLOCK]],
                    style_of(d) or "", space.standard(i) or "", *raw[i % BLOCK], *norm[i % BLOCK]])
    sys.stdout.flush()  # a closed pipe (`| head`) shows here, and cli.main ends quietly
    return EXIT_OK


def register(sub) -> None:
    t = sub.add_parser("table", help="print the designs of a space as CSV",
                       description="Print one CSV row per design of a .ctn space: id, seed, net, mechanism types, "
                                   "assembly class, standard style, whether it is one of the standards the space holds, "
                                   "and every metric raw and normalized.")
    t.add_argument("space", type=space_file_arg, help="a .ctn file from `cartonist space`")
    t.set_defaults(func=run)
