"""Cartonist: synthesis and exploration of non-standard folding-carton designs."""

from __future__ import annotations

from .box import Dims, DimensionError, parse_dims
from .design import Design, DesignError, MechanismSpec, load_design
from .pattern import Pattern, build_pattern
from .synthesis import SynthesisError, synthesize

__version__ = "0.1.0"

__all__ = [
    "Dims", "DimensionError", "parse_dims", "Design", "DesignError", "MechanismSpec", "load_design",
    "Pattern", "build_pattern", "SynthesisError", "synthesize", "__version__",
    "assembly", "show", "animate_fold", "Carton",
]

# Loaded on first use: build123d and the OCP viewer take seconds to import.
_LAZY = {
    "assembly": ("cartonist.geometry.assembly", "assembly"),
    "show": ("cartonist.viewer", "show"),
    "animate_fold": ("cartonist.viewer", "animate_fold"),
    "Carton": ("cartonist.carton", "Carton"),
}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        module, attr = _LAZY[name]
        value = getattr(import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
