"""CQ-editor script: cartons placed like any CadQuery feature, on a stack of points.

Four closed cartons stand on the corners of a rectangle drawn on the top face
of a pallet and a flat blank lies in the middle: ``carton`` follows the
workplane's plane and origin and places one carton per point on the stack.
"""

# -- parameters: edit these ---------------------------------------------------
PALLET = (400.0, 300.0, 20.0)  # pallet size, mm
LENGTH, WIDTH, HEIGHT = 120.0, 80.0, 50.0  # carton inside size, mm
SEED = 3
# ------------------------------------------------------------------------------

import os
import sys

import cadquery as cq

if "__file__" in globals():
    _here = os.path.dirname(os.path.abspath(__file__))
    if _here not in sys.path:
        sys.path.insert(0, _here)

import cq_carton  # noqa: E402, F401 - registers cq.Workplane.carton

try:
    show_object  # noqa: B018 - injected by CQ-editor
except NameError:
    from cq_carton import show_object

pallet = cq.Workplane("XY").box(*PALLET, centered=(True, True, False))
cartons = (pallet.faces(">Z").workplane()
           .rect(PALLET[0] - LENGTH - 20, PALLET[1] - WIDTH - 20, forConstruction=True).vertices()
           .carton(LENGTH, WIDTH, HEIGHT, seed=SEED, folded=True))
top = pallet.faces(">Z").workplane()
blank = top.carton(LENGTH / 3, WIDTH / 3, HEIGHT / 3, seed=SEED)

show_object(pallet, name="pallet", options={"color": (150, 110, 70)})
show_object(cartons, name="cartons", options={"color": (222, 184, 135)})
show_object(blank, name="blank", options={"color": (240, 220, 180)})
