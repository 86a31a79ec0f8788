"""The standard styles inside every design space: stored, marked, queried, compared.

Every space holds RTE, STE, French RTE, tuck/snap-lock and tuck/auto-lock made
for its box in its board, evaluated on its metrics. They are designs of the
space (after the accepted samples, with negative seeds), marked by name in the
file, the table, the pick and the explorer's scatter, and take no part in
accepting samples.
"""

from __future__ import annotations

import csv
import io
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from cartonist.checks.assembly import assembly_class
from cartonist.checks.metrics import evaluate
from cartonist.cli.main import main
from cartonist.design.design import load_design
from cartonist.errors import CartonistError
from cartonist.model.board import board_named
from cartonist.space import file as sf
from cartonist.space.space import DesignSpace
from cartonist.styles import STYLES, make_style, style_of, style_pattern
from cartonist.styles.compare import space_standards
from tests.test_space_scale import accepted_by_the_rule

DIMS = (120, 80, 50)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[DesignSpace, Path]:
    path = tmp_path_factory.mktemp("standards") / "s.ctn"
    return DesignSpace.build(DIMS, n=30, seed=40, workers=2, path=path, progress=False), path


def test_every_standard_style_is_a_design_of_the_space(built):
    sp, path = built
    assert sp.standards == tuple(STYLES) and len(sp) == sp.n_accepted + len(STYLES)
    assert sp.n_samples == 30 and sp.n_accepted + sp.n_rejected + sp.n_failed == 30
    for k, name in enumerate(STYLES):
        row = sp.standard_rows[name]
        assert row == sp.n_accepted + k and sp.standard(row) == name and int(sp.seeds[row]) == -1 - k
        d = sp.design(row)
        assert d == make_style(name, DIMS, sp.board) and style_of(d) == name and d.seed is None
        pattern = style_pattern(name, DIMS, sp.board)
        raw = evaluate(pattern, sp.metric_names, sp.ease_weights)
        assert sp.raw[row].tolist() == [raw[n] for n in sp.metric_names]  # the same numbers, not close ones
        assert sp.assembly(row) == assembly_class(pattern).kind
    assert sp.assembly(sp.standard_rows["tuck_autolock"]) == "crash_lock"
    assert all(sp.standard(i) is None for i in range(sp.n_accepted))
    # the normalization spans them too: every normalized value is in [0, 1]
    assert (sp.normalized >= 0).all() and (sp.normalized <= 1).all()
    assert "standard styles among them: rte, ste, french_rte, tuck_snaplock, tuck_autolock" in sp.summary()


def test_the_file_stores_them_and_the_checksum_covers_them(built, tmp_path):
    sp, path = built
    conn = sqlite3.connect(path)
    rows = conn.execute("SELECT style, position, error FROM standards ORDER BY position").fetchall()
    conn.close()
    assert rows == [(name, k, None) for k, name in enumerate(STYLES)]
    again = DesignSpace.load(path, cache=False)
    assert again.standards == sp.standards and np.array_equal(again.raw, sp.raw)
    assert [again.design_json(i) for i in range(len(again))] == [sp.design_json(i) for i in range(len(sp))]
    # a standard changed behind the checksum's back is a damaged file
    bad = tmp_path / "bad.ctn"
    bad.write_bytes(path.read_bytes())
    for statement, match in (("UPDATE standards SET metrics = '[1, 2, 3]' WHERE style = 'rte'", "checksum mismatch"),
                             ("DROP TABLE standards", "standards table is missing")):
        conn = sqlite3.connect(bad)
        conn.execute(statement)
        conn.commit()
        conn.close()
        with pytest.raises(ValueError, match=match):
            DesignSpace.load(bad, cache=False)


def test_standards_take_no_part_in_accepting_samples(built):
    sp, path = built
    meta, rows = sf.read(path)
    samples = [r for r in rows if r.style is None and r.ok]
    assert [r.accepted for r in samples] == accepted_by_the_rule(meta, samples)
    # a standard is kept even when a sample of its structure lies on top of it
    assert [r.style for r in rows if r.style is not None] == list(STYLES)


def test_a_query_may_return_a_standard_and_says_so(built):
    sp, _ = built
    for name, row in sp.standard_rows.items():
        target = dict(zip(sp.metric_names, sp.normalized[row].tolist()))
        got = sp.query(target)[0]
        assert got.distance == 0.0 and got.index == row
        assert got.style == name and got.to_dict()["standard"] == name and f"standard {name}" in repr(got)
    first = sp.query({"efficiency": 0.5})[0]
    assert (first.style is None) == (first.index < sp.n_accepted)


def test_a_box_a_style_does_not_fit_records_why(tmp_path):
    path = tmp_path / "slim.ctn"
    sp = DesignSpace.build((200, 20, 60), n=3, workers=1, path=path, progress=False)
    assert sp.standards == ("rte", "ste", "french_rte", "tuck_snaplock")
    conn = sqlite3.connect(path)
    error = conn.execute("SELECT error FROM standards WHERE style = 'tuck_autolock'").fetchone()[0]
    conn.close()
    assert error.startswith("style: ")


def test_the_space_command_table_and_pick_mark_them(built, tmp_path, capsys):
    sp, path = built
    out = tmp_path / "c.ctn"
    assert main(["space", "120x80x50", "-n", "4", "-o", str(out), "--processes", "1", "--no-progress"]) == 0
    assert "standard styles among them: rte, ste" in capsys.readouterr().out
    assert main(["table", str(path)]) == 0
    table = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [r["standard"] for r in table] == [""] * sp.n_accepted + list(STYLES)
    assert all(r["seed"] == "" for r in table[sp.n_accepted:]) and all(r["seed"] for r in table[:sp.n_accepted])
    assert [r["style"] for r in table[sp.n_accepted:]] == list(STYLES)
    row = sp.standard_rows["tuck_snaplock"]
    flags = [f"--{n}={v!r}" for n, v in zip(sp.metric_names, sp.normalized[row].tolist())]
    want = sp.query(dict(zip(sp.metric_names, sp.normalized[row].tolist())))[0]
    assert main(["pick", str(path), *flags, "-o", str(tmp_path / "p"), "--formats", "svg"]) == 0
    said = capsys.readouterr().out
    assert want.style == "tuck_snaplock" and "(standard style tuck_snaplock)" in said
    assert load_design(tmp_path / "p" / "design.json") == sp.design(row)
    # in another board, the standard is made again for that board
    assert main(["pick", str(path), *flags, "-o", str(tmp_path / "q"), "--formats", "svg", "--caliper", "1.5",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["standard"] == "tuck_snaplock"
    assert load_design(tmp_path / "q" / "design.json") == make_style("tuck_snaplock", DIMS, caliper=1.5)


def test_the_explorer_marks_the_space_s_own_standards(built):
    sp, _ = built
    names = ("efficiency", "stability")
    marks = dict(space_standards(sp, names))
    assert list(marks) == list(STYLES)
    cols = [sp.metric_names.index(n) for n in names]
    for name, row in sp.standard_rows.items():
        assert marks[name] == sp.normalized[row, cols].tolist()


def test_a_version_2_file_loads_without_standards_and_is_not_extended(built, tmp_path):
    sp, path = built
    old = tmp_path / "v2.ctn"
    old.write_bytes(path.read_bytes())
    conn = sqlite3.connect(old)
    conn.execute("DROP TABLE standards")
    conn.execute("DELETE FROM meta WHERE key = 'openings'")
    rows = list(sf.stored_rows(conn, version=2))
    conn.executemany("UPDATE meta SET value = ? WHERE key = ?",
                     [("2", "version"), (json.dumps(sf.checksum(rows, version=2)), "checksum")])
    conn.execute("PRAGMA user_version = 2")
    conn.commit()
    conn.close()
    v2 = DesignSpace.load(old)
    assert v2.standards == () and len(v2) == sp.n_accepted and v2.standard(0) is None
    assert np.array_equal(v2.raw, sp.raw[:sp.n_accepted])
    # the explorer makes the styles for its box instead
    marks = dict(space_standards(v2, v2.metric_names))
    assert set(marks) == set(STYLES)
    with pytest.raises(CartonistError, match="space file version 2.*no standard styles.*overwrite"):
        DesignSpace.build(DIMS, n=40, seed=40, workers=1, path=old, progress=False)
    grown = DesignSpace.build(DIMS, n=30, seed=40, workers=1, path=old, progress=False, overwrite=True)
    assert grown.standards == tuple(STYLES)


def test_a_fit_on_a_space_of_another_board_remakes_a_standard(built):
    sp, _ = built
    row = sp.standard_rows["rte"]
    d = sp.design_in(row, board_named("e-flute"))
    assert d == make_style("rte", DIMS, "e-flute") and d.board.caliper > 1


# -- synthesis among other openings: the crash-lock bottom in synthesized designs ------------------
ALL_OPENINGS = ("tuck_and_tongue", "lock_123", "crash_lock_bottom")


def test_generate_takes_the_openings_to_draw_among(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["generate", "120x80x50", "--seed", "57", "--openings", ",".join(ALL_OPENINGS), "-o", str(out),
                 "--formats", "svg"]) == 0
    d = load_design(out / "design.json")
    assert {m.face: m.type for m in d.mechanisms}["bottom"] == "crash_lock_bottom"
    assert "assembly crash_lock" in capsys.readouterr().out.replace("crash-lock", "crash_lock")
    for bad, why in (("glue_tab", "not an opening mechanism: glue_tab"), ("", "at least one"),
                     ("lock_123,lock_123", "repeat")):
        assert main(["generate", "120x80x50", "--openings", bad, "-o", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert why in err and len(err.strip().splitlines()) == 1
    assert main(["generate", "120x80x50", "--style", "rte", "--openings", "lock_123", "-o", str(tmp_path / "x")]) == 2
    assert "--openings" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_the_openings_help_names_the_synthesis_defaults():
    import argparse

    from cartonist.cli.args import add_openings_option
    from cartonist.mechanisms import synthesis_classes

    parser = argparse.ArgumentParser()
    add_openings_option(parser)
    help_text = next(a.help for a in parser._actions if a.dest == "openings")
    assert ",".join(c.type for c in synthesis_classes("opening")) in help_text


def test_a_space_samples_among_its_openings_and_records_them(tmp_path, capsys):
    path = tmp_path / "o.ctn"
    assert main(["space", "120x80x50", "-n", "24", "--seed", "50", "-o", str(path), "--processes", "2",
                 "--no-progress", "--openings", ",".join(ALL_OPENINGS)]) == 0
    capsys.readouterr()
    sp = DesignSpace.load(path)
    assert sp.openings == ALL_OPENINGS and sf.read_meta(path)["openings"] == list(ALL_OPENINGS)
    sampled = [sp.design(i) for i in range(sp.n_accepted)]
    crash = [i for i, d in enumerate(sampled) if any(m.type == "crash_lock_bottom" for m in d.mechanisms)]
    assert crash and all(sp.assembly(i) == "crash_lock" for i in crash)
    from cartonist import synthesize

    i = crash[0]
    assert sampled[i] == synthesize((120, 80, 50), seed=int(sp.seeds[i]), openings=ALL_OPENINGS).design
    # other openings are other options; the default space records none
    with pytest.raises(CartonistError, match="other openings"):
        DesignSpace.build(DIMS, n=30, seed=50, workers=1, path=path, progress=False)
    with pytest.raises(CartonistError, match="openings must be a non-empty sequence"):
        DesignSpace.build(DIMS, n=3, workers=1, progress=False, openings=("glue_tab",))
    plain = DesignSpace.build(DIMS, n=3, workers=1, progress=False)
    assert plain.openings is None and plain.meta["openings"] is None


def test_a_standard_s_name_near_the_right_edge_goes_left_of_its_diamond():
    from cartonist.explorer.scatter import Scatter

    x = np.array([[0.1, 0.2, 0.3], [0.9, 0.8, 0.7]])
    svg = Scatter(x, ["efficiency", "ease", "stability"],
                  standards=[("tuck_autolock", [1.0, 0.5, 0.5]), ("rte", [0.0, 0.5, 0.5])]).base_svg(0)
    assert 'text-anchor="end" fill="#6a1b9a">tuck_autolock</text>' in svg
    assert 'text-anchor="start" fill="#6a1b9a">rte</text>' in svg
