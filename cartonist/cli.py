"""The ``cartonist`` command line.

Every bad input ends with a one-line ``cartonist: error: ...`` on stderr and
exit code 2; nothing is written in that case. Heavy modules are imported only
by the subcommand that needs them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad input from the command line: exit 2 with a one-line message."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        raise UsageError(message)


def _dims(text: str):
    from .box import parse_dims

    try:
        return parse_dims(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text!r}") from None
    if v < 0 or v >= 2**63:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer below 2^63, got {text!r}")
    return v


def _formats(text: str) -> tuple[str, ...]:
    from .exchange import FORMATS

    items = tuple(dict.fromkeys(t.strip().lower() for t in text.split(",") if t.strip()))
    bad = [t for t in items if t not in FORMATS]
    if bad or not items:
        raise argparse.ArgumentTypeError(f"unknown format(s) {', '.join(bad) or text!r}; choose from {','.join(FORMATS)}")
    return items


def _out_dir(path: str) -> Path:
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"output path {p} exists and is not a folder")
    return p


def _prepare_dir(p: Path) -> None:
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"cannot create output folder {p}: {e.strerror or e}") from None


def write_outputs(pattern, out: Path, formats) -> list[Path]:
    """Render design.json and every format first, then write each atomically."""
    from .atomic import write_bytes
    from .exchange import default_filename, render

    payload = {"design.json": pattern.design.to_json().encode("utf-8")}
    for fmt in formats:
        payload[default_filename(fmt)] = render(fmt, pattern)
    _prepare_dir(out)
    written = []
    for name, data in payload.items():
        try:
            write_bytes(out / name, data)
        except OSError as e:
            raise UsageError(f"cannot write {out / name}: {e.strerror or e}") from None
        written.append(out / name)
    return written


def summary(pattern) -> str:
    d = pattern.design
    kinds = {}
    for m in d.mechanisms:
        kinds.setdefault(m.type, []).append(m.face)
    parts = []
    for t in ("tuck_and_tongue", "lock_123"):
        for f in kinds.get(t, []):
            parts.append(f"{t} on {f}")
    tabs = len(kinds.get("glue_tab", []))
    parts.append(f"{tabs} glue tab{'s' if tabs != 1 else ''}")
    x0, y0, x1, y1 = pattern.bounds
    eff = pattern.area / ((x1 - x0) * (y1 - y0))
    seed = f", seed {d.seed}" if d.seed is not None else ""
    return (f"carton {d.dims} mm{seed}: net {d.net}, " + ", ".join(parts) + "\n"
            f"  flat {x1 - x0:.1f} x {y1 - y0:.1f} mm, area {pattern.area:.0f} mm2, "
            f"material efficiency {eff:.3f}")


# -- subcommands ---------------------------------------------------------
def cmd_generate(args) -> int:
    from .exchange import FORMATS
    from .synthesis import synthesize

    out = _out_dir(args.output)
    pattern = synthesize(args.dims, seed=args.seed)
    written = write_outputs(pattern, out, args.formats or FORMATS)
    print(summary(pattern))
    print("  wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def cmd_audit(args) -> int:
    from .audit import audit
    from .design import load_design
    from .pattern import build_pattern

    design = load_design(args.design)
    report = audit(build_pattern(design))
    if report.ok:
        print(f"{args.design}: all {len(report.checks)} checks pass")
        if args.verbose:
            print(report)
        return EXIT_OK
    print(f"{args.design}: {len(report.failed)} of {len(report.checks)} checks failed")
    for c in report.failed:
        print(f"FAIL  {c.name}: {c.detail}")
    return EXIT_FAILED


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="cartonist", description="Synthesize, audit and export folding-carton designs.")
    p.add_argument("--version", action="version", version=f"cartonist {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    g = sub.add_parser("generate", help="synthesize a design for a box and write its files")
    g.add_argument("dims", type=_dims, metavar="LxWxH", help="inside dimensions in mm, e.g. 120x80x50")
    g.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    g.add_argument("-o", "--output", default="out", help="output folder (default out/)")
    g.add_argument("--formats", type=_formats, default=None, help="comma-separated formats (default all)")
    g.set_defaults(func=cmd_generate)

    a = sub.add_parser("audit", help="check a design.json; exit 0 if it passes, 1 if not")
    a.add_argument("design", help="path to design.json")
    a.add_argument("-v", "--verbose", action="store_true", help="list every check")
    a.set_defaults(func=cmd_audit)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except UsageError as e:
        print(f"cartonist: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as e:  # DimensionError, DesignError, SynthesisError, ...
        print(f"cartonist: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("cartonist: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
