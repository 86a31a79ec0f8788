"""DXF dieline (R2010, millimetres) through ezdxf.

The outer cut outline is one closed LWPOLYLINE whose arcs stay arcs (bulges);
slits are LINEs on the cut layer; creases are LINEs on the crease layer.
Output is byte-stable: ezdxf's fixed-metadata mode replaces time stamps and
GUIDs.
"""

from __future__ import annotations

import io

import ezdxf

from ..pattern import Pattern
from .layers import DEFAULT_LAYERS, LayerStyle, LineKind
from .lines import crease_paths, cut_paths


def dxf_document(pattern: Pattern, layers: dict[LineKind, LayerStyle] | None = None):
    """An ezdxf document of the dieline."""
    layers = {**DEFAULT_LAYERS, **(layers or {})}
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    doc.header["$INSUNITS"] = 4
    doc.header["$MEASUREMENT"] = 1
    for kind in (LineKind.CUT, LineKind.CREASE):
        st = layers[kind]
        if st.linetype.upper() not in doc.linetypes:
            raise ValueError(f"unknown DXF line type {st.linetype!r} for layer {st.name}")
        doc.layers.add(st.name, color=st.aci, linetype=st.linetype.upper())
    msp = doc.modelspace()
    cut = layers[LineKind.CUT].name
    crease = layers[LineKind.CREASE].name
    for path in cut_paths(pattern):
        if path.closed:
            msp.add_lwpolyline(
                [(x, y, 0, 0, b) for (x, y), b in zip(path.points, path.bulges)],
                format="xyseb", close=True, dxfattribs={"layer": cut},
            )
        else:
            msp.add_line(path.points[0], path.points[1], dxfattribs={"layer": cut})
    for path in crease_paths(pattern):
        msp.add_line(path.points[0], path.points[1], dxfattribs={"layer": crease})
    return doc


def dxf_text(pattern: Pattern, layers=None) -> str:
    """The DXF file as text, identical for identical patterns."""
    saved = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        doc = dxf_document(pattern, layers)
        # ezdxf collects CLASS entries from a set; fix their order.
        doc.classes.add_required_classes(doc.dxfversion)
        doc.classes.classes = dict(sorted(doc.classes.classes.items()))
        buf = io.StringIO()
        doc.write(buf)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = saved
    return buf.getvalue()


def dxf_bytes(pattern: Pattern, layers=None) -> bytes:
    """The DXF dieline (ASCII DXF, UTF-8)."""
    return dxf_text(pattern, layers).encode("utf-8")
