"""Scripted variants: one DXF dieline per product listed in a CSV file.

    python examples/batch_dxf.py examples/products.csv -o out/batch/ [--layers inventor] [--clearance 2]

Each row of the CSV (``name,length,width,height[,seed]``, inside sizes in mm;
``seed`` defaults to 0) becomes ``<name>.dxf`` in the output folder, made
with the :class:`cartonist.Carton` API; ``--clearance`` adds that much on every
side (for sizes measured on the product). Every row is checked and every
carton designed before anything is written; a bad file or row ends with one
line naming it and exit code 2.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from pathlib import Path

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
MAX_ROWS = 10_000


class Fail(Exception):
    """A bad input: one line, exit 2."""


def read_products(path: Path) -> list[dict]:
    """The rows of the CSV as ``{name, length, width, height, seed}``."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise Fail(f"cannot read {path}: {getattr(e, 'strerror', None) or e}") from None
    reader = csv.DictReader(text.splitlines())
    need = {"name", "length", "width", "height"}
    if reader.fieldnames is None or not need <= {f.strip() for f in reader.fieldnames}:
        raise Fail(f"{path}: the header must name {', '.join(sorted(need))} (and optionally seed)")
    rows, seen = [], set()
    for n, raw in enumerate(reader, start=2):
        row = {(k or "").strip(): (v or "").strip() for k, v in raw.items() if k is not None}
        if not any(row.values()):
            continue
        name = row["name"]
        if not NAME.match(name):
            raise Fail(f"{path}:{n}: bad product name {name!r} (letters, digits, _ . -)")
        if name in seen:
            raise Fail(f"{path}:{n}: product {name!r} listed twice")
        seen.add(name)
        try:
            sizes = [float(row[k]) for k in ("length", "width", "height")]
            seed = int(row.get("seed") or 0)
        except ValueError:
            raise Fail(f"{path}:{n}: sizes must be numbers and the seed an integer") from None
        rows.append({"name": name, "dims": sizes, "seed": seed, "line": n})
        if len(rows) > MAX_ROWS:
            raise Fail(f"{path}: more than {MAX_ROWS} products")
    if not rows:
        raise Fail(f"{path}: no products")
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="batch_dxf.py", description=__doc__.split("\n")[0])
    p.add_argument("csv", nargs="?", default=str(Path(__file__).with_name("products.csv")), help="products CSV")
    p.add_argument("-o", "--output", default="out/batch", help="output folder (default out/batch/)")
    p.add_argument("--layers", default=None, help="DXF layer map: default, inventor, or a .toml/.json file")
    p.add_argument("--clearance", type=float, default=0.0, help="mm added on every side (default 0)")
    args = p.parse_args(argv)
    from cartonist import Carton

    try:
        if not (0 <= args.clearance <= 1000):
            raise Fail(f"--clearance must be between 0 and 1000 mm, got {args.clearance:g}")
        layers = None
        if args.layers is not None:
            from cartonist.exchange.layers import load_layers

            layers = load_layers(args.layers)  # checked before any carton is made
        out = Path(args.output)
        if out.exists() and not out.is_dir():
            raise Fail(f"{out} exists and is not a folder")
        cartons = []
        for row in read_products(Path(args.csv)):
            length, width, height = (v + 2 * args.clearance for v in row["dims"])
            try:
                cartons.append((row["name"], Carton(length, width, height, seed=row["seed"])))
            except ValueError as e:
                raise Fail(f"{args.csv}:{row['line']} ({row['name']}): {e}") from None
        out.mkdir(parents=True, exist_ok=True)
        for name, carton in cartons:
            path = carton.export_dxf(out / f"{name}.dxf", layers=layers)
            w, h = carton.size
            print(f"{name:<12} {carton.dims} mm  net {carton.net:>2}  blank {w:6.1f} x {h:6.1f} mm  "
                  f"efficiency {carton.metrics['efficiency']:.3f}  -> {path}")
    except (Fail, ValueError) as e:
        print(f"batch_dxf: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
