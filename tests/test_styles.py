"""Standard styles on request (RTE, STE, French RTE, tuck top snap-lock and
auto-lock), their recognition by structure, and the comparison of a pick with a style."""

import json
import math

import numpy as np
import pytest

from cartonist import Carton, synthesize
from cartonist.checks.assembly import assembly_class
from cartonist.checks.audit import audit
from cartonist.cli.main import main
from cartonist.design.design import Design, MechanismSpec
from cartonist.errors import CartonistError
from cartonist.kernel.boards import board_problems
from cartonist.layout.build import build_pattern
from cartonist.model.board import Board
from cartonist.model.box import OPPOSITE
from cartonist.styles import STYLES, make_style, style_of, style_pattern
from cartonist.styles.compare import compare_to_style

MADE = list(STYLES)
DIMS = (120, 80, 50)
#: synthesized 120x80x50 designs whose structure is a standard style (found by a seed search)
SYNTHESIZED = {"rte": 297, "ste": 98, "french_rte": 510, "tuck_snaplock": 5}


def _walls(pattern):
    """Each tube wall's flat width along its bottom edge (the tube runs along the flat's x)."""
    names = [q.name for q in pattern.panels]
    out = {}
    for w in ("front", "right", "rear", "left"):
        pts = pattern.panel_points(names.index(w))
        out[w] = float(pts[:, 0].max() - pts[:, 0].min())
    return out


def _lid_hinge(design, face):
    """The wall the tuck lid on ``face`` hangs on, read from the trunk (not from the style code)."""
    (pair,) = [c for c in design.creases if face in c and set(c) - {face} <= {"front", "right", "rear", "left"}]
    return next(f for f in pair if f != face)


@pytest.mark.parametrize("caliper", [0.0, 0.45, 1.5])
@pytest.mark.parametrize("name", MADE)
def test_every_style_passes_the_full_audit_and_the_board_audit(name, caliper):
    p = style_pattern(name, DIMS, caliper=caliper)
    report = audit(p)
    assert report.ok, report.failure_summary
    assert any(c.name.startswith("glue: laps lie inside") and c.ok for c in report.checks)
    if caliper > 0:
        assert board_problems(p) == []
    # one straight inside joint: a straight-line gluer makes it (with a crash-lock section for the auto-lock)
    assert assembly_class(p).kind == ("crash_lock" if name == "tuck_autolock" else "line")
    assert style_of(p) == name and style_of(p.design) == name
    # a tube of four walls: three creases between them, one lap on the fourth corner
    ring = {"front", "right", "rear", "left"}
    assert sum(1 for c in p.design.creases if set(c) <= ring) == 3
    (lap,) = [m for m in p.design.mechanisms if m.type == "glue_tab"]
    assert lap.param_dict["lap"] == 0.0 and frozenset((lap.face, lap.edge)) not in {frozenset(c) for c in p.design.creases}


def test_the_rte_geometry_follows_the_notes():
    t = 0.0
    p = style_pattern("rte", DIMS, caliper=t)
    d = p.design
    top, bottom, lap = d.mechanisms
    assert (top.face, top.edge, bottom.face, bottom.edge) == ("top", "front", "bottom", "rear")
    assert _lid_hinge(d, "top") == "rear" and _lid_hinge(d, "bottom") == "front"  # on opposite walls
    assert _walls(p) == pytest.approx({"front": 120, "right": 80, "rear": 120, "left": 80}, abs=1e-6)
    q = top.param_dict
    assert q["tuck_width"] == pytest.approx(120 - 2 * (0.5 + t))  # 0.5 mm + t clearance a side
    assert q["tuck_depth"] == pytest.approx(20.0)  # clamp(0.25 W, 12, 25), W = 80
    assert q["dust_depth"] == pytest.approx((80 + 20) / 2)  # (W + T) / 2 on the top
    assert bottom.param_dict["dust_depth"] < q["dust_depth"]  # shallower: they sweep past the standing tuck
    assert q["tongue_width"] == 0 and q["slit_lock"] == 1.0
    assert lap.param_dict["depth"] == pytest.approx(12.0)  # clamp(0.1 H, 12, 20), H = 50
    inset = (50 - lap.param_dict["length"]) / 2 - (1.0 + t)
    assert math.degrees(math.atan2(inset, 12.0)) == pytest.approx(15.0)
    # the flat area is the box's surface plus every flap, panel by panel
    areas = [p.panel_area(i) for i in range(len(p.panels))]
    trunk = sum(a for a, q_ in zip(areas, p.panels) if q_.is_trunk)
    assert trunk == pytest.approx(2 * (120 * 80 + 80 * 50 + 120 * 50), rel=1e-9)
    assert p.area == pytest.approx(sum(areas), rel=1e-9)


def test_rte_ste_and_french_rte_differ_only_in_where_the_parts_hang():
    pats = {n: style_pattern(n, DIMS, caliper=0) for n in ("rte", "ste", "french_rte")}
    hinges = {n: (_lid_hinge(p.design, "top"), _lid_hinge(p.design, "bottom")) for n, p in pats.items()}
    assert hinges["ste"][0] == hinges["ste"][1]  # both lids on the same (back) wall
    for n in ("rte", "french_rte"):
        assert hinges[n][0] == OPPOSITE[hinges[n][1]]
    joint = {n: frozenset((m.face, m.edge)) for n, p in pats.items() for m in p.design.mechanisms if m.type == "glue_tab"}
    assert hinges["rte"][1] in joint["rte"] and hinges["rte"][0] not in joint["rte"]
    assert hinges["french_rte"][0] in joint["french_rte"] and hinges["french_rte"][1] not in joint["french_rte"]
    # the same panels, so the same board, within the shallower bottom dust flaps each needs to fold
    tops = {n: p.design.mechanisms[0].param_dict for n, p in pats.items()}
    assert tops["rte"] == tops["ste"] == tops["french_rte"]
    # in the flat, an STE's lids stand in one column of the strip, an RTE's in two, on either side of it
    for n, p in pats.items():
        names = [q.name for q in p.panels]
        top, bottom = (p.panel_points(names.index(f)) for f in ("top", "bottom"))
        same_column = abs(top[:, 0].min() - bottom[:, 0].min()) < 1e-6
        assert same_column == (n == "ste")
        assert top[:, 1].min() >= bottom[:, 1].max() - 1e-6 or bottom[:, 1].min() >= top[:, 1].max() - 1e-6


@pytest.mark.parametrize("dims", [(90, 90, 90), (60, 40, 120), (200, 50, 30), (40, 30, 25), (80, 120, 50),
                                  (50, 200, 30)])
def test_styles_fit_other_boxes(dims):
    for name in MADE:
        if name == "tuck_autolock" and abs(dims[0] - dims[1]) < 5:
            continue  # its main flaps need a bottom longer than it is deep (tests/test_crash_lock.py)
        p = style_pattern(name, dims)
        report = audit(p)
        assert report.ok, (name, report.failure_summary)
        assert style_of(p) == name and board_problems(p) == []


def test_style_parameters_take_the_range_checks():
    c = Carton.style("ste", 120, 80, 50, tuck_depth=15, dust_depth=30, lap_width=14)
    top, bottom, lap = c.design.mechanisms
    assert top.param_dict["tuck_depth"] == bottom.param_dict["tuck_depth"] == 15.0
    assert top.param_dict["dust_depth"] == 30.0 and lap.param_dict["depth"] == 14.0
    assert c.audit().ok and style_of(c) == "ste"
    again = c.with_params(0, tuck_depth=16)  # the ordinary with_params and checks
    assert again.design.mechanisms[0].param_dict["tuck_depth"] == 16.0 and style_of(again) == "ste"
    for bad, words in ((dict(tuck_depth=1e4), "outside"), (dict(lap_width=3), "outside"),
                       (dict(fold=1), "unknown style parameters"), (dict(tuck_depth=float("nan")), "finite")):
        with pytest.raises(CartonistError, match=words):
            Carton.style("rte", 120, 80, 50, **bad)
    with pytest.raises(CartonistError, match="unknown style"):
        make_style("rtee", DIMS)
    with pytest.raises(ValueError):
        make_style("rte", (120, -80, 50))
    with pytest.raises(CartonistError, match="not fit"):
        make_style("rte", (12, 8, 5))


@pytest.mark.parametrize("name,seed", sorted(SYNTHESIZED.items()))
def test_a_synthesized_design_of_the_same_structure_is_recognized(name, seed):
    d = synthesize(DIMS, seed=seed).design
    assert style_of(d) == name
    # the structure, read independently: two ends, a ring of three creases and one lap
    ends = {m.face: m.type for m in d.mechanisms if m.type != "glue_tab"}
    assert ends["top"] == "tuck_and_tongue"
    if name == "tuck_snaplock":
        assert ends["bottom"] == "lock_123"
    else:
        ht, hb = _lid_hinge(d, "top"), _lid_hinge(d, "bottom")
        (joint,) = [frozenset((m.face, m.edge)) for m in d.mechanisms if m.type == "glue_tab"]
        assert (ht == hb) == (name == "ste")
        assert name == "ste" or (hb in joint) == (name == "rte")
    # independent of the parameters: any other valid draw is the same style
    rng = np.random.default_rng(3)
    specs = tuple(m.with_params(d.bind(m).sample(rng)) for m in d.mechanisms)
    other = Design(d.dims, d.creases, specs, None, board=d.board)
    assert style_of(other) == name and other.mechanisms != d.mechanisms


def test_what_is_not_a_style():
    assert style_of(synthesize(DIMS, seed=7)) is None
    d = make_style("rte", DIMS)
    lap = d.mechanisms[2]
    outside = Design(d.dims, d.creases, d.mechanisms[:2] + (lap.with_params({**lap.param_dict, "lap": 1.0}),),
                     board=d.board)
    assert style_of(outside) is None  # a manufacturer's joint laps inside
    # lids hinged on walls side by side: a tube with tuck ends, but no style
    creases = (("bottom", "left"), ("top", "rear"), ("front", "right"), ("right", "rear"), ("rear", "left"))
    specs = (MechanismSpec("tuck_and_tongue", "top", "front"), MechanismSpec("tuck_and_tongue", "bottom", "right"),
             MechanismSpec("glue_tab", "front", "left"))
    side = Design(d.dims, creases, specs)
    assert style_of(side) is None
    with pytest.raises(TypeError):
        style_of("rte")


def test_design_json_names_the_style_only_when_there_is_one(tmp_path):
    from cartonist.exchange import design_json_bytes

    text = design_json_bytes(style_pattern("french_rte", DIMS)).decode()
    assert json.loads(text)["style"] == "french_rte"
    assert Design.from_json(text) == make_style("french_rte", DIMS)  # written, not read
    assert "style" not in json.loads(design_json_bytes(synthesize(DIMS, seed=7)))
    assert json.loads(design_json_bytes(synthesize(DIMS, seed=SYNTHESIZED["ste"])))["style"] == "ste"
    golden = open("tests/golden/designs/120x80x50-seed7.json").read()
    assert Design.from_json(golden).to_json() == golden


def test_cli_generate_style_and_list(tmp_path, capsys):
    out = tmp_path / "rte"
    assert main(["generate", "120x80x50", "--style", "rte", "-o", str(out), "--formats", "svg"]) == 0
    text = capsys.readouterr().out
    assert "style rte: reverse tuck end (ECMA A20.20.03.01)" in text
    data = json.loads((out / "design.json").read_text())
    assert data["style"] == "rte" and data["seed"] is None
    assert main(["generate", "--style", "list"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert [row.split()[0] for row in listing] == list(STYLES)
    assert "A20.20.01.01" in listing[1] and listing[2].split()[1] == "-"
    for argv, words in ((["generate", "120x80x50", "--style", "box"], "unknown style"),
                        (["generate", "--style", "rte"], "needs a box size"),
                        (["generate", "120x80x50", "--style", "rte", "--seed", "3", "-o", str(tmp_path / "x")],
                         "--seed, --lap and --openings"),
                        (["generate", "120x80x50", "--style", "ste", "--lap", "outside", "-o", str(tmp_path / "y")],
                         "--seed, --lap and --openings")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0]


def test_compare_to_style_is_the_styles_own_metrics():
    from cartonist.checks.metrics import evaluate

    p = synthesize(DIMS, seed=3)
    cmp = compare_to_style(p, "rte")
    rte = style_pattern("rte", DIMS, p.design.board)
    want = evaluate(rte)
    for name in ("efficiency", "ease", "stability"):
        assert cmp["rows"][name]["style"] == pytest.approx(want[name])
        assert cmp["rows"][name]["difference"] == pytest.approx(cmp["rows"][name]["design"] - want[name])
    assert cmp["rows"]["area"]["style"] == pytest.approx(rte.area)
    assert cmp["rows"]["area"]["design"] == pytest.approx(p.area)
    assert cmp["assembly"] == {"design": assembly_class(p).kind, "style": "line"}
    with pytest.raises(CartonistError):
        compare_to_style(p, "nope")


def test_cli_pick_vs_rte_and_the_table_style_column(tmp_path, capsys):
    from cartonist.space.space import DesignSpace

    path = tmp_path / "s.ctn"
    DesignSpace.build(DIMS, n=10, workers=1, progress=False, path=path)
    assert main(["pick", str(path), "--efficiency", "1", "--vs", "rte", "-o", str(tmp_path / "p"),
                 "--formats", "svg"]) == 0
    text = capsys.readouterr().out
    assert "vs rte (reverse tuck end" in text and "area (mm2)" in text
    assert main(["pick", str(path), "--efficiency", "1", "--vs", "ste", "-o", str(tmp_path / "q"), "--formats",
                 "svg", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    ste = style_pattern("ste", DIMS)
    assert doc["vs"]["style"]["name"] == "ste"
    assert doc["vs"]["rows"]["area"]["style"] == pytest.approx(ste.area)
    assert doc["vs"]["rows"]["efficiency"]["design"] == pytest.approx(doc["properties"]["raw"]["efficiency"])
    assert set(doc["vs"]["assembly"]) == {"design", "style"}
    assert main(["pick", str(path), "--efficiency", "1", "--vs", "box", "-o", str(tmp_path / "r")]) == 2
    capsys.readouterr()
    assert main(["table", str(path)]) == 0
    rows = capsys.readouterr().out.splitlines()
    head = rows[0].split(",")
    assert "style" in head
    col = head.index("style")
    space = DesignSpace.load(path)
    for (_, _, text_), row in zip(space.design_jsons(), rows[1:]):
        assert row.split(",")[col] == (style_of(json.loads(text_)) or "")


def test_a_board_is_the_styles_board():
    p = style_pattern("tuck_snaplock", DIMS, Board(0.6))
    assert p.design.board.caliper == 0.6 and p.caliper == 0.6
    zero = style_pattern("tuck_snaplock", DIMS, caliper=0)
    assert p.area > zero.area  # the walls grow with the board they wrap
    assert build_pattern(p.design).vertices.tolist() == p.vertices.tolist()


def test_the_explorer_marks_the_standards_by_name():
    from cartonist.checks.metrics import evaluate
    from cartonist.explorer.scatter import Scatter
    from cartonist.styles.compare import standard_points

    pts = dict(standard_points(DIMS, None, ("efficiency", "stability")))
    assert set(pts) == set(STYLES)
    assert pts["rte"]["efficiency"] == pytest.approx(evaluate(style_pattern("rte", DIMS), ("efficiency",))["efficiency"])
    assert "tuck_autolock" not in dict(standard_points((90, 90, 90), None, ("efficiency",)))  # it does not fit
    x = np.array([[0.1, 0.2, 0.3], [0.9, 0.8, 0.7]])
    plain = Scatter(x, ["efficiency", "ease", "stability"]).base_svg(0)
    marked = Scatter(x, ["efficiency", "ease", "stability"], standards=[("rte", [0.25, 0.75, 0.5]),
                                                                         ("ste", [2.0, -1.0, 0.5])]).base_svg(0)
    assert "cx-standard" not in plain and marked.count('class="cx-standard"') == 2
    assert ">rte</text>" in marked and ">ste</text>" in marked


def test_the_styles_gallery_example_renders_every_style(tmp_path):
    import runpy
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    example = runpy.run_path(str(root / "examples" / "styles_gallery.py"))
    files = example["build"](DIMS, 10, {"efficiency": 1.0})
    for name in STYLES:
        for kind in ("flat", "folded"):
            data = files[f"{name}-{kind}.png"]
            assert data.startswith(b"\x89PNG") and len(data) > 5_000
    assert {n for n in files if n.endswith("-bottom.png")} == {"tuck_snaplock-bottom.png", "tuck_autolock-bottom.png"}
    table = files["metrics.md"].decode()
    rows = [r for r in table.splitlines() if r.startswith("| ") and not r.startswith("| design")]
    assert [r.split("|")[1].strip() for r in rows[:len(STYLES)]] == list(STYLES)
    assert rows[-1].startswith("| best non-standard (seed ")
    assert all(r.rstrip().endswith("| passes |") for r in rows)
    # the pictures and the table the README text shows are in the repository
    for name in STYLES:
        assert (root / "docs" / "img" / "styles" / f"{name}-flat.png").stat().st_size > 5_000
    assert "docs/img/styles/rte-flat.png" in (root / "README.md").read_text()
