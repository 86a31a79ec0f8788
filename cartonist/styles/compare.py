"""A design beside a standard style for the same box: is it better, and by how much?

:func:`compare_to_style` makes the style (:func:`cartonist.styles.make_style`)
for the design's box in the design's board and evaluates both on the same
metrics (material efficiency W, folding ease E and stability S by default,
any registered metric by name), plus the flat material area and the assembly
class (:func:`cartonist.checks.assembly.assembly_class`). ``cartonist pick
... --vs rte`` prints it as a table and adds it to ``--json``.

>>> from cartonist import synthesize
>>> cmp = compare_to_style(synthesize((120, 80, 50), seed=7), "rte", ("efficiency",))
>>> sorted(cmp["rows"]), cmp["style"]["name"]
(['area', 'efficiency'], 'rte')
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable, Mapping, Sequence

from cartonist.checks.metrics import DEFAULT_METRICS, evaluate
from cartonist.layout.build import as_pattern

__all__ = ["compare_to_style", "comparison_lines", "standard_points", "space_standards"]


def compare_to_style(pattern, style: str = "rte", names: Sequence[str] = DEFAULT_METRICS,
                     ease_weights: Mapping[str, float] | None = None,
                     normalize: Callable[[dict[str, float]], dict[str, float]] | None = None) -> dict[str, Any]:
    """``pattern``'s metrics beside those of ``style`` made for the same box and board.

    Returns ``{"style": {name, label, ecma}, "rows": {metric: {"design",
    "style", "difference"}}, "assembly": {"design", "style"}}``; ``rows``
    holds every metric of ``names`` and ``"area"`` (the flat material area,
    mm2; lower is less board). With ``normalize`` (a space's
    ``normalize_raw``) each metric row also has ``"design_normalized"`` and
    ``"style_normalized"``.

    Raises:
        CartonistError: an unknown style, or a box the style does not fit.
    """
    from cartonist.checks.assembly import assembly_class
    from cartonist.styles import get_style, style_pattern

    pattern = as_pattern(pattern)
    info = get_style(style)
    design = pattern.design
    dims = design.source.dims if design.source is not None else design.dims
    standard = style_pattern(info.name, dims, design.board)
    names = tuple(names)
    mine = evaluate(pattern, names, ease_weights)
    theirs = evaluate(standard, names, ease_weights)
    rows: dict[str, dict[str, float]] = {}
    for n in names:
        rows[n] = {"design": float(mine[n]), "style": float(theirs[n]), "difference": float(mine[n] - theirs[n])}
    if normalize is not None:
        a, b = normalize(dict(mine)), normalize(dict(theirs))
        for n in names:
            rows[n]["design_normalized"] = float(a[n])
            rows[n]["style_normalized"] = float(b[n])
    rows["area"] = {"design": float(pattern.area), "style": float(standard.area),
                    "difference": float(pattern.area - standard.area)}
    return {
        "style": {"name": info.name, "label": info.label, "ecma": info.ecma or None},
        "rows": rows,
        "assembly": {"design": assembly_class(pattern).kind, "style": assembly_class(standard).kind},
    }


def comparison_lines(cmp: Mapping[str, Any]) -> list[str]:
    """:func:`compare_to_style`'s result as the lines of a terminal table."""
    s = cmp["style"]
    code = f", ECMA {s['ecma']}" if s["ecma"] else ""
    name = s["name"]
    out = [f"  vs {name} ({s['label']}{code}), same box and board:",
           f"  {'metric':<12} {'this':>14} {name:>14} {'difference':>14}"]
    for metric, row in cmp["rows"].items():
        label = "area (mm2)" if metric == "area" else metric
        out.append(f"  {label:<12} {row['design']:>14.6g} {row['style']:>14.6g} {row['difference']:>+14.6g}")
    a = cmp["assembly"]
    out.append(f"  {'assembly':<12} {a['design']:>14} {a['style']:>14}")
    return out


def standard_points(dims, board, names: Sequence[str], ease_weights: Mapping[str, float] | None = None,
                    normalize: Callable[[dict[str, float]], dict[str, float]] | None = None
                    ) -> list[tuple[str, dict[str, float]]]:
    """``(style, metrics)`` of every standard style that fits a ``dims`` box in
    ``board``: raw metrics of ``names``, or normalized by ``normalize`` (a space's
    ``normalize_raw``) when given. Styles the box does not fit are left out.
    The explorer marks these in its scatter plots (computed once per box, board
    and metrics)."""
    from cartonist.model.board import as_board
    from cartonist.model.box import Dims

    dims = dims if isinstance(dims, Dims) else Dims(*dims)
    weights = tuple(sorted((ease_weights or {}).items()))
    raw = _standard_raw(dims, as_board(board), tuple(names), weights)
    return [(name, normalize(dict(values)) if normalize is not None else dict(values)) for name, values in raw]


@lru_cache(maxsize=32)
def _standard_raw(dims, board, names: tuple[str, ...], weights: tuple[tuple[str, float], ...]):
    from cartonist.errors import CartonistError
    from cartonist.styles import STYLES, style_pattern

    out = []
    for name in STYLES:
        try:
            pattern = style_pattern(name, dims, board)
        except CartonistError:
            continue
        values = evaluate(pattern, names, dict(weights) or None)
        out.append((name, tuple((k, float(v)) for k, v in values.items())))
    return tuple(out)


def space_standards(space, names: Sequence[str]) -> list[tuple[str, list[float]]]:
    """``(style, normalized values of names)`` of every standard style of ``space``, for
    marking them: the rows the space holds (:attr:`~cartonist.space.space.DesignSpace.standards`),
    or, for a space file of before standards were stored, the styles made for its box
    here (:func:`standard_points`; none when a metric cannot be evaluated in this process)."""
    from cartonist.errors import CartonistError

    if space.standards:
        cols = [space.metric_names.index(n) for n in names]
        return [(name, [float(space.normalized[row, c]) for c in cols]) for name, row in space.standard_rows.items()]
    try:
        return [(n, [v[k] for k in names]) for n, v in
                standard_points(space.dims, space.board, names, space.ease_weights, space.normalize_raw)]
    except CartonistError:  # a metric this process cannot evaluate (a custom one not registered)
        return []
