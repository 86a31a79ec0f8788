"""Design spaces and boards, and the assembly class of each design.

A space is sampled in one board (recorded in the ``.ctn`` meta; another board
is "other options"), its designs load in it, and every sample records its
assembly class so that ``query(..., assembly=)`` and ``pick --assembly`` are a
filter. Files of version 1 (before boards and assembly classes) load as
caliper 0 and refuse the filter.
"""

from __future__ import annotations

import csv
import io
import json
import sqlite3
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cartonist.checks.assembly import KINDS, assembly_class
from cartonist.checks.metrics import evaluate
from cartonist.cli.commands.pick import ASSEMBLY_CHOICES
from cartonist.cli.main import main
from cartonist.design.design import load_design
from cartonist.errors import CartonistError
from cartonist.layout.build import build_pattern
from cartonist.model.board import ZERO_BOARD, Board, board_named
from cartonist.space import file as sf
from cartonist.space import index as si
from cartonist.space.space import DesignSpace
from cartonist.styles import make_style

DIMS = (120, 80, 50)
GOLDEN_V1 = Path(__file__).parent / "golden" / "designs" / "120x80x50-seed7.json"


@pytest.fixture(scope="module")
def heavy(tmp_path_factory) -> tuple[DesignSpace, Path]:
    path = tmp_path_factory.mktemp("board") / "heavy.ctn"
    return DesignSpace.build(DIMS, n=40, seed=100, workers=2, path=path, progress=False, board="fbb-heavy"), path


def test_a_space_is_sampled_and_loaded_in_its_board(heavy):
    sp, path = heavy
    board = board_named("fbb-heavy")
    assert sp.board == board and sf.read_meta(path)["board"] == board.to_dict()
    # every sample, the one the client runs first and those of the workers, is in the board
    for _, _, text in sp.design_jsons():
        assert json.loads(text)["board"] == board.to_dict()
    again = DesignSpace.load(path)
    assert again.board == board
    assert all(again.design(i).board == board and again.pattern(i).caliper == 0.6 for i in range(0, len(again), 7))
    m = again.query({"efficiency": 0.9}, k=1)[0]
    assert m.pattern.design.board == board
    # the stored metrics are those of the design in that board
    i = len(again) // 2
    got = evaluate(again.pattern(i), again.metric_names, again.ease_weights)
    assert np.allclose([got[n] for n in again.metric_names], again.raw[i])
    assert "fbb-heavy, 0.6 mm board" in again.summary()


def test_a_caliper_overrides_and_another_board_is_other_options(heavy, tmp_path):
    sp, path = heavy
    zero = DesignSpace.build(DIMS, n=6, seed=3, workers=1, progress=False, caliper=0)
    assert zero.board.caliper == 0 and all(zero.design(i).caliper == 0 for i in range(len(zero)))
    with pytest.raises(CartonistError, match="with other board"):
        DesignSpace.build(DIMS, n=40, seed=100, workers=1, path=path, progress=False)  # the default board
    with pytest.raises(CartonistError, match="with other board"):
        DesignSpace.build(DIMS, n=60, seed=100, workers=1, path=path, progress=False, caliper=0.5)
    # the same board continues it (here: nothing to do), overwrite replaces it
    assert DesignSpace.build(DIMS, n=40, seed=100, workers=1, path=path, progress=False,
                             board=Board(0.6, name="fbb-heavy")).board == sp.board
    copy = tmp_path / "copy.ctn"
    copy.write_bytes(path.read_bytes())
    other = DesignSpace.build(DIMS, n=8, seed=100, workers=1, path=copy, progress=False, board="zero", overwrite=True)
    assert other.board.caliper == 0 and other.n_accepted <= 8 and len(other.standards) == 5


def test_every_design_records_its_assembly_class(heavy):
    sp, path = heavy
    assert ASSEMBLY_CHOICES == KINDS == sf.ASSEMBLY_KINDS
    assert sp.has_assembly
    kinds = [sp.assembly(i) for i in range(len(sp))]
    assert kinds == [assembly_class(sp.pattern(i)).kind for i in range(len(sp))]
    assert "line" in kinds and "hand" in kinds  # 120x80x50 has both (the test would not test much otherwise)
    # the class is in the file and in the index cached next to it
    conn = sqlite3.connect(path)
    stored = dict(conn.execute("SELECT seed, assembly FROM samples WHERE accepted = 1"))
    stored.update((-1 - pos, kind) for pos, kind in conn.execute("SELECT position, assembly FROM standards"))
    conn.close()
    assert [stored[int(s)] for s in sp.seeds] == kinds
    with np.load(si.index_path(path), allow_pickle=False) as z:
        assert [sf.ASSEMBLY_KINDS[c] for c in z["assembly"]] == kinds


def test_query_by_assembly_is_the_nearest_of_that_class(heavy):
    sp, _ = heavy
    sp = DesignSpace.load(heavy[1])
    target = {"efficiency": 0.8, "ease": 0.4}
    for kind in ("line", "hand"):
        rows = [i for i in range(len(sp)) if sp.assembly(i) == kind]
        pts = sp.normalized[rows][:, [0, 1]]
        d = np.sqrt(((pts - [0.8, 0.4]) ** 2).sum(axis=1))
        got = sp.query(target, k=min(3, len(rows)), assembly=kind)
        assert [m.index for m in got] == [rows[j] for j in np.argsort(d, kind="stable")[:len(got)]]
        assert all(sp.assembly(m.index) == kind for m in got)
        assert got[0].distance == pytest.approx(float(d.min()))
    # the samples are glued on a line or by hand; the auto-lock standard is the crash-lock design
    assert [sp.standard(m.index) for m in sp.query(target, assembly="crash_lock")] == ["tuck_autolock"]
    slim = DesignSpace.build((200, 20, 60), n=4, workers=1, progress=False)  # no auto-lock bottom fits it
    assert "tuck_autolock" not in slim.standards and "rte" in slim.standards
    with pytest.raises(CartonistError, match="no design of this space is assembled 'crash_lock'"):
        slim.query(target, assembly="crash_lock")
    with pytest.raises(CartonistError, match="assembly must be one of"):
        sp.query(target, assembly="glued")
    n_line = sum(1 for i in range(len(sp)) if sp.assembly(i) == "line")
    with pytest.raises(CartonistError, match=rf"k must be an integer in \[1, {n_line}\]"):
        sp.query(target, k=n_line + 1, assembly="line")


# -- files of version 1 ----------------------------------------------------------------------------
def write_version_1(path: Path) -> None:
    """A space file as Cartonist wrote them before boards: no board in the meta, no assembly column,
    version 1 designs, the checksum over six fields."""
    text = GOLDEN_V1.read_text()
    design = json.loads(text)
    assert design["version"] == 1 and "board" not in design
    compact = json.dumps(design, separators=(",", ":"))
    from cartonist.space.accept import topology_key

    raw = evaluate(build_pattern(load_design(GOLDEN_V1)))
    rows = [sf.Row(7, compact, topology_key(design), json.dumps(list(raw.values())), None, 1),
            sf.Row(8, None, None, None, "synthesis: no valid pattern", 0)]
    meta = {"format": "cartonist-space", "version": 1, "dims": design["dims"], "seed": 7, "n": 2,
            "metrics": [{"name": n, "higher_is_better": True, "description": n} for n in raw],
            "ease_weights": {}, "metric_threshold": 0.01, "geometry_threshold": 0.05, "complete": True,
            "checksum": sf.checksum(rows, version=1), "created_by": "cartonist 0.1"}
    conn = sqlite3.connect(path)
    conn.executescript("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
                       "CREATE TABLE samples(seed INTEGER PRIMARY KEY, design TEXT, topology TEXT, metrics TEXT, "
                       "error TEXT, accepted INTEGER NOT NULL DEFAULT 0);")
    conn.execute(f"PRAGMA application_id = {sf.APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.executemany("INSERT INTO meta VALUES (?, ?)", [(k, json.dumps(v)) for k, v in meta.items()])
    conn.executemany("INSERT INTO samples VALUES (?, ?, ?, ?, ?, ?)",
                     [(r.seed, r.design, r.topology, r.metrics, r.error, r.accepted) for r in rows])
    conn.commit()
    conn.close()


@pytest.fixture
def old(tmp_path) -> Path:
    path = tmp_path / "old.ctn"
    write_version_1(path)
    return path


def test_a_version_1_file_loads_as_caliper_0_without_assembly_classes(old):
    for cache in (False, True, True):  # scanned, then the cached index written and read
        sp = DesignSpace.load(old, cache=cache)
        assert sp.board == ZERO_BOARD and sp.board.caliper == 0
        assert len(sp) == 1 and sp.n_failed == 1 and not sp.has_assembly and sp.assembly(0) is None
        d = sp.design(0)
        assert d.board == ZERO_BOARD and d == load_design(GOLDEN_V1)
        assert sp.pattern(0).caliper == 0
        assert sp.query({"efficiency": 1.0})[0].index == 0
        with pytest.raises(CartonistError, match="built before assembly classes were recorded"):
            sp.query({"efficiency": 1.0}, assembly="line")
    # a build never continues or extends it; overwriting it makes a version 2 file
    with pytest.raises(CartonistError, match="space file version 1"):
        DesignSpace.build(DIMS, n=4, seed=7, workers=1, path=old, progress=False, caliper=0)
    new = DesignSpace.build(DIMS, n=4, seed=7, workers=1, path=old, progress=False, overwrite=True)
    assert new.has_assembly and sf.read_meta(old)["version"] == sf.VERSION


def test_the_cli_on_a_version_1_file(old, tmp_path, capsys):
    assert main(["table", str(old)]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert len(rows) == 1 and rows[0]["assembly"] == "" and rows[0]["seed"] == "7"
    out = tmp_path / "pk"
    assert main(["pick", str(old), "--efficiency", "0.9", "--assembly", "line", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "built before assembly classes were recorded" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert main(["pick", str(old), "--efficiency", "0.9", "-o", str(out), "--formats", "svg"]) == 0
    assert json.loads((out / "design.json").read_text())["version"] == 1  # caliper 0, as it was made


# -- the command line -------------------------------------------------------------------------------
def test_space_pick_and_table_with_boards_and_assembly(heavy, tmp_path, capsys):
    sp, path = heavy
    assert main(["table", str(path)]) == 0
    table = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [r["assembly"] for r in table] == [sp.assembly(i) for i in range(len(sp))]
    assert list(table[0])[:5] == ["id", "seed", "net", "mechanisms", "assembly"]
    # pick --assembly: the nearest line-glued design, written through the board audit
    out = tmp_path / "line"
    assert main(["pick", str(path), "--efficiency", "0.2", "--assembly", "line", "-o", str(out),
                 "--formats", "svg"]) == 0
    said = capsys.readouterr().out
    d = load_design(out / "design.json")
    assert assembly_class(d).kind == "line" and d.board == sp.board
    assert "assembly line" in said and "board audit: passes" in said
    want = sp.query({"efficiency": 0.2}, assembly="line")[0]
    assert d == want.design
    # --caliper: the same design made in another board, its metrics in that board
    out2 = tmp_path / "thin"
    assert main(["pick", str(path), "--efficiency", "0.2", "--assembly", "line", "-o", str(out2),
                 "--formats", "svg", "--caliper", "0.3", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    thin = load_design(out2 / "design.json")
    assert thin.caliper == 0.3 and thin.creases == d.creases and thin.mechanisms == d.mechanisms
    assert doc["in_board"]["board"]["caliper"] == 0.3
    assert doc["in_board"]["raw"] == pytest.approx(evaluate(build_pattern(thin), sp.metric_names, sp.ease_weights))
    # bad values are one line, exit 2
    assert main(["pick", str(path), "--efficiency", "0.2", "--assembly", "glued", "-o", str(tmp_path / "x")]) == 2
    assert "invalid choice" in capsys.readouterr().err
    slim = tmp_path / "slim.ctn"
    DesignSpace.build((200, 20, 60), n=4, workers=1, progress=False, path=slim)  # no auto-lock bottom fits it
    assert main(["pick", str(slim), "--efficiency", "0.2", "--assembly", "crash_lock",
                 "-o", str(tmp_path / "x")]) == 2
    assert "no design of this space is assembled 'crash_lock'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_space_command_takes_a_board(tmp_path, capsys):
    out = tmp_path / "b.ctn"
    assert main(["space", "120x80x50", "-n", "6", "-o", str(out), "--processes", "1", "--no-progress",
                 "--board", "fbb-light"]) == 0
    assert "fbb-light, 0.35 mm board" in capsys.readouterr().out
    assert DesignSpace.load(out).board == board_named("fbb-light")
    assert main(["space", "120x80x50", "-n", "6", "-o", str(out), "--processes", "1", "--no-progress",
                 "--caliper", "0.5"]) == 2
    assert "other board" in capsys.readouterr().err
    assert main(["space", "120x80x50", "-n", "6", "-o", str(out), "--processes", "1", "--no-progress",
                 "--caliper", "0.5", "--overwrite"]) == 0
    assert DesignSpace.load(out).board.caliper == 0.5
    assert main(["space", "120x80x50", "-n", "6", "-o", str(out), "--caliper", "99"]) == 2
    assert "caliper must be at most" in capsys.readouterr().err


def test_fit_picks_from_a_space_and_makes_the_design_in_its_board(tmp_path):
    from cartonist.api.fit import fit_product
    from tests.test_batch import box_stl

    product = tmp_path / "p.stl"
    product.write_text(box_stl(116, 76, 46))  # 120 x 80 x 50 inside with 2 mm clearance
    zero = DesignSpace.build(DIMS, n=12, seed=5, workers=1, progress=False, board="zero")
    fits = next(i for i in range(zero.n_accepted) if not replace(zero.design(i), board=board_named("fbb")).problems())
    for row in (fits, zero.standard_rows["rte"]):  # a sampled design, and a standard style
        target = dict(zip(zero.metric_names, zero.normalized[row].tolist()))  # exactly that design's place
        want = zero.query(target)[0].design
        assert want == zero.design(row)
        fit = fit_product(product, 2.0, target=target, space=zero)  # the fit's board: the default one
        got = fit.pattern.design
        assert got.board == board_named("fbb") and got.creases == want.creases
        if row == fits:  # the same design in the fit's board
            assert got.mechanisms == want.mechanisms
        else:  # the style made again for the board (its tuck clearances follow the caliper)
            assert got == make_style("rte", DIMS, "fbb") and got.mechanisms != want.mechanisms
        same = fit_product(product, 2.0, target=target, space=zero, board="zero")
        assert same.pattern.design == want
