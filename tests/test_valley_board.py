"""Valley (concave) creases in a board: a stepped carton made in real board.

At a valley crease the boards bend the other way: their printed sides meet at
the outside corner, the bend is a quarter-round about that corner, and each
board's flat part ends ``t tan(a / 2)`` short of the cavity's reflex edge. The
OCC board audit referees it: no two boards share volume, the cavity is clear
of every board, and every cavity face has a board on it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cartonist import synthesize
from cartonist.checks.audit import audit
from cartonist.cli.main import main
from cartonist.kernel.boards import board_problems
from cartonist.layout.build import build_pattern
from cartonist.layout.thick import bends
from cartonist.make.retarget import Target, retarget

DIMS = (120, 80, 50)
STEP = Target(step=("front", 30, 20))


@pytest.mark.parametrize("caliper", [0.3, 0.45, 1.5])
@pytest.mark.parametrize("seed", [3, 5])
def test_a_stepped_carton_in_a_board_passes_the_board_audit(seed, caliper):
    r = retarget(synthesize(DIMS, seed=seed, caliper=caliper).design, STEP)
    p = build_pattern(r)
    assert p.caliper == caliper and audit(p).ok
    assert board_problems(p) == []
    # the riser's crease to the tread is the one valley: its bend turns about the outside corner
    riser = [q.name for q in p.panels].index("front")
    assert p.panels[riser].fold_angle == pytest.approx(-90.0)
    (bend,) = [b for b in bends(p, np.asarray(p.motions, float), True) if b.panel == riser]
    assert bend.valley
    p_in, p_out, c_out, c_in = bend.section
    assert np.allclose(p_out, c_out, atol=1e-6)  # the printed sides meet: the sector's centre
    assert np.linalg.norm(p_in - p_out) == pytest.approx(caliper) and np.linalg.norm(c_in - p_out) == pytest.approx(caliper)
    # the cavity's reflex edge: the tread's plane meets the riser's; the boards' inside faces
    # stop t short of it along each (t tan 45 deg), so nothing of the board enters the notch's corner
    solid = p.solid
    lo, hi = solid.bbox
    z_tread = float(solid.face("front_tread")[:, 2].max())
    tread = [q.name for q in p.panels].index("front_tread")
    up, out = p.levels[tread], p.levels[riser]  # how far each inside surface lies out from its cavity face
    assert p_in[2] == pytest.approx(z_tread + up, abs=1e-6) and c_in[2] == pytest.approx(z_tread + up + caliper, abs=1e-6)
    assert math.isclose(z_tread, hi[2] - 20, abs_tol=1e-9)  # the notch is 20 mm high
    riser_plane = solid.face("front")
    normal = np.cross(riser_plane[1] - riser_plane[0], riser_plane[2] - riser_plane[0])
    normal /= np.linalg.norm(normal)
    assert abs(float((p_in - riser_plane[0]) @ normal)) == pytest.approx(out + caliper)  # the tread stops t short
    assert abs(float((c_in - riser_plane[0]) @ normal)) == pytest.approx(out, abs=1e-6)  # the riser's inside there


def cli_retarget(tmp_path, capsys, seed: int, target: list[str], formats: str):
    """``cartonist generate 120x80x50 --seed SEED`` in the default board, then
    ``cartonist retarget`` of its design with the ``target`` options: the
    retargeted folder and what the command printed."""
    src = tmp_path / "src"
    assert main(["generate", "120x80x50", "--seed", str(seed), "-o", str(src), "--formats", "fold"]) == 0
    capsys.readouterr()
    out = tmp_path / "retargeted"
    assert main(["retarget", str(src / "design.json"), *target, "-o", str(out), "--formats", formats]) == 0
    return out, capsys.readouterr().out


def test_cli_retargets_a_board_design_onto_a_step(tmp_path, capsys):
    out, said = cli_retarget(tmp_path, capsys, 3, ["--step", "front:30x20"], "svg,dxf")
    assert "board audit: passes" in said and (out / "pattern.dxf").stat().st_size > 0
