"""File formats, each in its own module, found through a registry.

Every format has a *renderer* ``render(pattern, **options) -> bytes``;
:func:`write` renders first and then writes atomically, so a failure never
leaves a half-written file.
"""

from __future__ import annotations

from importlib import import_module
from typing import Callable

from ..atomic import write_bytes

#: format name -> (module, renderer function, file name used by ``generate``)
_TABLE: dict[str, tuple[str, str, str]] = {
    "svg": ("svg", "svg_bytes", "pattern.svg"),
    "dxf": ("dxf", "dxf_bytes", "pattern.dxf"),
    "fold": ("fold", "fold_bytes", "pattern.fold"),
}

FORMATS: tuple[str, ...] = tuple(_TABLE)


def default_filename(fmt: str) -> str:
    """File name that ``generate`` gives format ``fmt`` in its output folder."""
    return _TABLE[_known(fmt)][2]


def _known(fmt: str) -> str:
    if fmt not in _TABLE:
        raise ValueError(f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
    return fmt


def renderer(fmt: str) -> Callable[..., bytes]:
    """The renderer of format ``fmt``."""
    module, func, _ = _TABLE[_known(fmt)]
    return getattr(import_module(f"{__name__}.{module}"), func)


def render(fmt: str, pattern, **options) -> bytes:
    return renderer(fmt)(pattern, **options)


def write(fmt: str, pattern, path, **options) -> None:
    """Render ``pattern`` as ``fmt`` and write it to ``path`` atomically."""
    write_bytes(path, render(fmt, pattern, **options))
