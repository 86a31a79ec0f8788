"""Retargeting to non-cuboid cartons: frustum, slant, L-step, rounded corner, tray."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cartonist import Design, DesignError, synthesize
from cartonist.checks.audit import audit
from cartonist.cli.main import main
from cartonist.layout.build import build_pattern
from cartonist.layout.folding import folding_sequence
from cartonist.make.retarget import RetargetError, Target, retarget
from cartonist.model.targets import target_solid
from cartonist.model.transforms import apply


def _closed_on_solid(pattern):
    pattern = pattern.zero if pattern.zero is not None else pattern  # the cavity, inside the board
    solid = pattern.solid
    for i, p in enumerate(pattern.panels):
        pts = apply(pattern.motions[i], pattern.panel_outline(i, 8))
        assert all(solid.contains_point_on_face(p.face, q, pattern.tol) for q in pts), p.name


def test_frustum_reuses_topology_and_sequence():
    src = synthesize((120, 80, 60), seed=1)
    r = retarget(src.design, Target(top=(90, 55)))
    p = build_pattern(r)
    assert audit(p).ok
    assert r.net == src.design.net and r.creases == src.design.creases
    assert [m.type for m in r.mechanisms] == [m.type for m in src.design.mechanisms]
    # the cuboid's folding sequence, with one step more: the front wall leans in over the
    # cavity, so a tongue standing on it would be crossed by the closing lid; it leans out first
    labels = [s.label for s in folding_sequence(src).steps]
    labels.insert(labels.index("tuck on top (past square)"), "tongue leans out of top's way")
    assert [s.label for s in folding_sequence(p).steps] == labels
    solid = p.solid
    top = solid.face("top")
    assert np.allclose(top[:, :2].max(axis=0) - top[:, :2].min(axis=0), (90, 55))
    # walls lean in: each folds past square from the bottom, by the lean of its trapezoid
    wall_folds = {x.name: x.fold_angle for x in p.panels if x.is_trunk and x.name in ("front", "rear", "left", "right")
                  and p.panels[x.parent].name == "bottom"}
    lean = {"front": math.degrees(math.atan2((80 - 55) / 2, 60)), "rear": math.degrees(math.atan2((80 - 55) / 2, 60)),
            "left": math.degrees(math.atan2((120 - 90) / 2, 60)), "right": math.degrees(math.atan2((120 - 90) / 2, 60))}
    assert wall_folds and all(math.isclose(a, 90 + lean[n], rel_tol=1e-9) for n, a in wall_folds.items())
    _closed_on_solid(p)
    # the parameters were projected into the new ranges
    for m in r.mechanisms:
        assert not r.bind(m).violations(m.param_dict)


@settings(max_examples=25, deadline=None)
@given(st.floats(60, 400), st.floats(60, 400), st.floats(30, 300), st.integers(0, 10**6),
       st.floats(0.55, 1.0), st.floats(0.55, 1.0))
def test_property_random_tapers_pass_their_audit_or_say_why(length, width, height, seed, a, b):
    src = synthesize((length, width, height), seed=seed).design
    try:
        r = retarget(src, Target(top=(a * length, b * width)))
    except RetargetError as e:
        assert str(e)  # a reason is always given
        return
    p = build_pattern(r)
    assert audit(p).ok
    _closed_on_solid(p)


def test_mild_tapers_mostly_succeed():
    ok = 0
    for seed in range(12):
        try:
            retarget(synthesize((120, 80, 50), seed=seed).design, Target(top=(108, 72)))
            ok += 1
        except RetargetError:
            pass
    assert ok >= 9


def test_slanted_top():
    r = retarget(synthesize((120, 80, 50), seed=7).design, Target(slant=20))
    p = build_pattern(r)
    assert audit(p).ok
    lo, hi = p.solid.bbox
    assert math.isclose(hi[2] - lo[2], 70)
    front = p.solid.face("front")
    assert math.isclose(front[:, 2].max(), 70) and math.isclose(p.solid.face("rear")[:, 2].max(), 50)


def test_l_shaped_step_splits_the_wall_and_its_tabs():
    src = synthesize((120, 80, 50), seed=7, board="zero").design  # (in a board: tests/test_valley_board.py)
    r = retarget(src, Target(step=("front", 30, 20)))
    p = build_pattern(r)
    assert audit(p).ok
    names = {x.name for x in p.panels if x.is_trunk}
    assert {"front_lower", "front_tread", "front"} <= names  # the wall is three panels
    assert sum(1 for e in p.edges if e[2] == "V") == 1  # the concave edge is a reverse crease
    solid = p.solid
    assert len(solid.face("left")) == 6 and len(solid.face("right")) == 6  # L-shaped walls
    # every seam along the notch has its own tab: the two L-walls meet the three front pieces
    # in three edges each; one of them may be a crease, the rest each carry one tab
    for wall in ("left", "right"):
        edges = [f for f in ("front_lower", "front_tread", "front") if f in solid.neighbours(wall)]
        assert len(edges) == 3
        closed = [m for m in r.mechanisms if {m.face, m.edge} in ({wall, f} for f in edges)]
        creased = [c for c in r.creases if set(c) in ({wall, f} for f in edges)]
        assert len(closed) + len(creased) == 3
    _closed_on_solid(p)


def test_rounded_corner_uses_zigzag_tabs():
    src = synthesize((120, 80, 50), seed=1).design
    r = retarget(src, Target(round_corner=("front", "right", 25, 5)))
    p = build_pattern(r)
    assert audit(p).ok
    strips = [x for x in p.panels if x.is_trunk and x.name.startswith("corner_")]
    assert len(strips) == 5
    teeth = [x for x in p.panels if x.role == "zigzag_tab"]
    assert len(teeth) == 10  # one tooth per strip, along the top and along the bottom
    assert {p.panels[t.parent].name for t in teeth} | {t.face for t in teeth} >= {"top", "bottom"}
    # the strips approximate a quarter circle of radius 25
    assert all(math.isclose(x.fold_angle, 90 / 5) or math.isclose(x.fold_angle, 90 / 10) for x in strips)
    _closed_on_solid(p)


def test_rounded_corner_in_a_board_closes_its_lid_and_laps_inside():
    """On the default board: per-wall dust flaps, teeth cleared of each other, the
    strip's gluing tab inside the wall it glues to (the strips curl before that wall rises)."""
    src = synthesize((120, 80, 50), seed=1).design
    r = retarget(src, Target(round_corner=("front", "right", 25, 5)))
    assert r.caliper > 0
    p = build_pattern(r)
    report = audit(p)
    assert report.ok, report.failure_summary
    # the lid: the rounded corner shortens the right wall's edge (55 of 80 mm); both flaps
    # keep the same reliefs, so the left flap is 25 mm longer and both cover >= 85%
    tuck = next(m for m in r.mechanisms if m.type == "tuck_and_tongue")
    mech = r.bind(tuck)
    params = tuck.param_dict
    lengths = dict(zip(mech.side_walls, mech.side_lengths))
    assert sorted(round(x, 6) for x in lengths.values()) == [55.0, 80.0]
    creases = {w: mech.dust_crease(params, ell) for w, ell in lengths.items()}
    assert math.isclose(creases["left"] - creases["right"], 25.0)
    assert all(creases[w] / lengths[w] >= 0.85 for w in lengths)
    assert len({round(ell - params["front_relief"] - creases[w], 9) for w, ell in lengths.items()}) == 1
    # the teeth: each crease stops 1 mm + caliper short of its edge's ends
    for spec in r.mechanisms:
        if spec.type == "zigzag_tab":
            tooth = r.bind(spec)
            (panel,) = tooth.panels(spec.param_dict)
            assert math.isclose(panel.hinge[0], 1.0 + r.caliper)
            assert math.isclose(panel.hinge[1], tooth.seam_length - 1.0 - r.caliper)
    # the tab on the strip seam laps inside the wall across the corner, which rises after the strips
    seq = folding_sequence(p)
    strip_tabs = [i for i, x in enumerate(p.panels) if x.role == "glue_tab" and x.parent is not None
                  and p.panels[x.parent].name.startswith("corner_")]
    assert len(strip_tabs) == 1
    (i,) = strip_tabs
    assert p.panels[i].side == "inside" and seq.layers[i] > 0
    labels = [s.label for s in seq.steps]
    across = p.panels[i].face
    assert max(labels.index(f"fold corner_{k}") for k in range(1, 6)) < labels.index(f"fold {across}")


def test_zero_thickness_teeth_still_meet_at_the_corners():
    src = synthesize((120, 80, 50), seed=1, board="zero").design
    r = retarget(src, Target(round_corner=("front", "right", 25, 5)))
    assert r.caliper == 0
    for spec in r.mechanisms:
        if spec.type == "zigzag_tab":
            tooth = r.bind(spec)
            (panel,) = tooth.panels(spec.param_dict)
            assert panel.hinge == (0.0, tooth.seam_length)


def test_dust_flaps_of_a_box_share_one_length():
    d = synthesize((120, 80, 50), seed=1).design
    spec = next(m for m in d.mechanisms if m.type == "tuck_and_tongue")
    mech = d.bind(spec)
    assert all(mech.dust_crease(spec.param_dict, ell) == spec.param_dict["dust_length"] for ell in mech.side_lengths)


def test_rounded_corner_refuses_a_123_lock_with_a_reason():
    src = next(d for d in (synthesize((120, 80, 50), seed=s).design for s in range(30))
               if any(m.type == "lock_123" for m in d.mechanisms))
    with pytest.raises(RetargetError, match="123-lock"):
        retarget(src, Target(round_corner=("front", "right", 20, 4)))


def test_open_tray_checks_only_the_remaining_faces():
    src = synthesize((150, 100, 40), seed=3).design
    r = retarget(src, Target(open=("top",)))
    p = build_pattern(r)
    report = audit(p)
    assert report.ok
    assert not any(x.face == "top" for x in p.panels)
    assert all(m.face != "top" and not (m.type != "glue_tab" and m.edge == "top") for m in r.mechanisms)
    def extent(q):
        pts = np.vstack([q.closed_points(i) for i in range(len(q.panels))])
        return pts.max(0) - pts.min(0)

    assert p.zero is not None and p.caliper > 0  # the default board
    assert np.allclose(extent(p.zero), (150, 100, 40))  # the cavity
    assert np.all(extent(p) > (150, 100, 40))  # the board lies outside it


def test_bad_targets_are_refused_with_reasons():
    d = synthesize((120, 80, 50), seed=7).design
    for bad in (Target(top=(0, 10)), Target(top=(200, 10)), Target(step=("front", 90, 10)),
                Target(open=("bottom",)), Target(slant=float("nan"))):
        with pytest.raises(RetargetError):
            retarget(d, bad)
    assert Target(top=(100, 60)).problems(d.dims) == []


def test_a_hexahedron_solid_is_accepted_as_target():
    d = synthesize((120, 80, 50), seed=2).design
    solid = target_solid(d.dims, Target(top=(110, 70)))
    r = retarget(d, solid)
    assert audit(build_pattern(r)).ok


def test_retargeted_design_json_round_trip_and_tamper():
    r = retarget(synthesize((120, 80, 50), seed=7, board="zero").design, Target(step=("front", 30, 20)))
    text = r.to_json()
    back = Design.from_json(text)
    assert np.array_equal(build_pattern(back).vertices, build_pattern(r).vertices)
    data = json.loads(text)
    data["mechanisms"][-1]["params"]["depth"] *= 0.5
    with pytest.raises(DesignError):
        Design.from_json(json.dumps(data))
    data = json.loads(text)
    data["target"]["step"][1] = 500
    with pytest.raises(DesignError):
        Design.from_json(json.dumps(data))


def test_cli_retarget_writes_every_format(tmp_path, capsys):
    src = tmp_path / "src"
    assert main(["generate", "120x80x50", "--seed", "7", "-o", str(src), "--formats", "svg"]) == 0
    out = tmp_path / "out"
    assert main(["retarget", str(src / "design.json"), "--top", "100x60", "-o", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"design.json", "pattern.svg", "pattern.dxf", "pattern.pdf", "pattern.cf2", "pattern.fold",
            "folded.step", "flat.step"} <= names
    assert main(["audit", str(out / "design.json")]) == 0
    capsys.readouterr()
    for bad in (["--top", "0x60"], ["--step", "roof:3x3"], [], ["--open", "lid"], ["--top", "300x60"]):
        assert main(["retarget", str(src / "design.json"), *bad, "-o", str(tmp_path / "x")]) == 2
        assert capsys.readouterr().err.startswith("cartonist: error:")
    assert not (tmp_path / "x").exists()


def test_retarget_pictures_script(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "examples/retarget_pictures.py", "-o", str(tmp_path), "--only", "tray"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from PIL import Image

    im = np.asarray(Image.open(tmp_path / "retarget-tray.png").convert("RGB"))
    assert im.shape[0] > 200 and im.shape[1] > 600
    assert (im < 200).any(axis=2).mean() > 0.02  # lines and shading, not a blank page


def _gusset_design():
    # the zero-thickness gusset (the paper's model); in a board: tests/test_gusset_board.py
    return retarget(synthesize((120, 80, 50), seed=7, board="zero").design, Target(crease_corner=("front", "right")))


def test_crease_corner_closes_the_corner_with_a_folding_gusset():
    r = _gusset_design()
    p = build_pattern(r)
    assert audit(p).ok
    assert not any(m.type == "glue_tab" and {m.face, m.edge} == {"front", "right"} for m in r.mechanisms)
    gussets = [i for i, x in enumerate(p.panels) if x.role == "gusset"]
    assert len(gussets) == 2
    assert math.isclose(sum(p.panel_area(i) for i in gussets), 50 * 50)  # the H x H square
    (a, b, i, j), = p.closures  # its diagonal is a crease between the two halves
    assert {i, j} == set(gussets)
    assert math.isclose(np.linalg.norm(p.vertices[a] - p.vertices[b]), 50 * math.sqrt(2))
    kinds = {e[2] for e in p.edges if {e[4], e[5]} == {i, j}}
    assert kinds <= {"M", "V"}
    # folded back flat against the outside of the front wall, as a double layer
    for g in gussets:
        pts = p.closed_points(g)
        assert np.allclose(pts[:, 1], 0, atol=1e-9) and pts[:, 0].min() >= 120 - 50 - 1e-9
    # FOLD writes the diagonal as a crease of +-180 degrees
    from cartonist.exchange.fold import fold_dict

    f = fold_dict(p)
    diag = [k for k, (u, w) in enumerate(f["edges_vertices"]) if {u, w} == {a, b}]
    assert f["edges_assignment"][diag[0]] in "MV" and abs(f["edges_foldAngle"][diag[0]]) == 180


def test_crease_corner_folds_with_the_diagonal_closed():
    p = build_pattern(_gusset_design())
    seq = folding_sequence(p)
    (a, b, i, j), = p.closures
    coupled = [k for k, s in enumerate(seq.steps) if "gusset" in s.label]
    assert len(coupled) == 7  # six coupled steps while the walls rise, one laying the fin flat
    worst_mid = 0.0
    for k in coupled:
        for t, limit in ((k, 1e-6), (k + 1, 1e-6), (k + 0.5, None)):
            m = seq.state_at(t)
            gap = np.abs(apply(m[i], p.vertices[[a, b]]) - apply(m[j], p.vertices[[a, b]])).max()
            if limit is not None:
                assert gap < limit  # exact at every step boundary
            else:
                worst_mid = max(worst_mid, gap)
    assert worst_mid < 0.02 * 50  # between them the piecewise motion opens it by under 2% of H


def test_crease_corner_preconditions_are_explained():
    d = synthesize((120, 80, 50), seed=0).design
    with pytest.raises(RetargetError, match="hinged on the bottom|not closed by a gluing tab"):
        for corner in (("front", "right"), ("front", "left"), ("rear", "right"), ("rear", "left")):
            retarget(d, Target(crease_corner=corner))
    with pytest.raises(RetargetError, match="square, straight walls"):
        retarget(d, Target(crease_corner=("front", "right"), top=(100, 60)))


def test_retargeted_step_and_dxf_read_back(tmp_path):
    """Exports of a retargeted carton open in real readers with the right geometry."""
    import ezdxf
    from build123d import import_step

    from cartonist.exchange import render

    p = build_pattern(retarget(synthesize((120, 80, 60), seed=1).design, Target(top=(90, 55))))
    path = tmp_path / "folded.step"
    path.write_bytes(render("step", p))
    shape = import_step(str(path))
    from cartonist.layout.thick import outside_size

    bb = shape.bounding_box()  # the cavity is [0, 120] x [0, 80] x [0, 60]; the default board lies outside it
    assert p.zero is not None and p.caliper > 0
    assert all(-3 < v < 0 for v in (bb.min.X, bb.min.Y, bb.min.Z))
    assert all(0 < v - w < 3 for v, w in zip((bb.max.X, bb.max.Y, bb.max.Z), (120, 80, 60)))
    assert np.allclose([bb.size.X, bb.size.Y, bb.size.Z], outside_size(p), atol=0.05)
    leaves = [s for s in shape.leaves] if hasattr(shape, "leaves") else []
    assert len(leaves) == len(p.panels) + sum(1 for x in p.panels if x.parent is not None)  # a board each, a bend per crease
    dxf = tmp_path / "p.dxf"
    dxf.write_bytes(render("dxf", p))
    doc = ezdxf.readfile(str(dxf))
    assert not doc.audit().has_errors
    from ezdxf.math import area as poly_area

    outline = doc.modelspace().query('LWPOLYLINE[layer=="CUT"]')[0]
    assert math.isclose(abs(poly_area(list(ezdxf.path.make_path(outline).flattening(0.001)))), p.area, rel_tol=1e-5)


def test_readme_retarget_commands_run_as_written(tmp_path, monkeypatch, capsys):
    """Every command of the README's retarget block, after its first `generate`, succeeds."""
    import re
    import shlex
    from pathlib import Path

    readme = (Path(__file__).parent.parent / "README.md").read_text()
    block = re.search(r"```sh\n(cartonist retarget .*?)```", readme, re.S).group(1)
    commands = [shlex.split(line.split("#")[0]) for line in block.splitlines() if line.startswith("cartonist ")]
    assert sum(c[1] == "retarget" for c in commands) == 6
    monkeypatch.chdir(tmp_path)
    assert main(["generate", "120x80x50", "--seed", "7", "-o", "out/", "--formats", "fold"]) == 0  # the README's first
    for argv in commands:
        assert main(argv[1:]) == 0, (argv, capsys.readouterr().err)
    for folder in ("frustum", "slant", "step", "round", "gusset", "tray"):
        assert audit(build_pattern(Design.from_json((tmp_path / folder / "design.json").read_text()))).ok


def test_one_reason_for_both_strip_walls_is_said_once():
    d = synthesize((120, 80, 50), seed=0).design
    with pytest.raises(RetargetError) as e:
        retarget(d, Target(round_corner=("front", "right", 20, 4)))
    assert "strips on" not in str(e.value) and str(e.value).count("zigzag_tab on corner_3/bottom") == 1


def test_a_gusset_carton_has_metrics():
    from cartonist.checks.metrics import evaluate, folding_ease_by_kind

    pattern = build_pattern(_gusset_design())
    assert folding_ease_by_kind(pattern)["corner_gusset"] < 0  # its own folding-ease weight
    values = evaluate(pattern)
    assert all(math.isfinite(v) for v in values.values())
