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
]
