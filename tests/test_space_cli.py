"""``cartonist space``, ``pick`` and ``table`` as a user runs them."""

import csv
import io
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from cartonist.checks import metrics as M
from cartonist.checks.audit import audit
from cartonist.cli.main import main
from cartonist.design.design import Design, load_design
from cartonist.layout.build import build_pattern
from cartonist.space.space import DesignSpace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "cartonist", *args], capture_output=True, text=True, timeout=300,
                          cwd=ROOT, **kw)


def tab_count(pattern) -> float:
    """A user metric, registered with --metric tabs=tests.test_space_cli:tab_count."""
    return float(sum(1 for p in pattern.panels if p.role == "glue_tab"))


def slow_tab_count(pattern) -> float:
    """tab_count, slowed down so that an interruption always lands mid-build."""
    time.sleep(0.05)
    return tab_count(pattern)


@pytest.fixture(scope="module")
def space_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "space.ctn"
    r = run("space", "120x80x50", "-n", "80", "-o", str(path), "--seed", "500", "--processes", "2",
            "--metric", "tabs=tests.test_space_cli:tab_count:min")
    assert r.returncode == 0, r.stderr
    assert "design space for a 120x80x50 mm box" in r.stdout and f"wrote {path}" in r.stdout
    assert "80 samples" in r.stdout and "tabs" in r.stdout
    assert "sampling" in r.stderr  # the progress bar
    return path


@pytest.fixture
def tabs_metric():
    M.register_metric("tabs", "tests.test_space_cli:tab_count", higher_is_better=False, replace=True)
    yield
    M.unregister_metric("tabs")


def test_space_writes_a_loadable_file(space_file):
    sp = DesignSpace.load(space_file)
    assert sp.n_samples == 80 and sp.metric_names == ("efficiency", "ease", "stability", "tabs")
    assert not sp.metrics[3].higher_is_better
    for i in range(len(sp)):  # the user metric's values, computed in the workers
        assert sp.raw[i, 3] == sum(1 for m in sp.design(i).mechanisms if m.type == "glue_tab")
    assert len(set(sp.raw[:, 3].tolist())) > 1


def test_pick_writes_audited_files_and_prints_target_vs_actual(space_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["pick", str(space_file), "--efficiency", "0.8", "--ease", "0.3", "--stability", "0.6",
                 "-o", str(out)]) == 0
    text = capsys.readouterr().out
    sp = DesignSpace.load(space_file)
    m = sp.query({"efficiency": 0.8, "ease": 0.3, "stability": 0.6})[0]
    assert f"design {m.index} of {len(sp)}" in text and f"distance {m.distance:.4g}" in text
    for name, t in (("efficiency", 0.8), ("ease", 0.3), ("stability", 0.6)):
        line = next(row for row in text.splitlines() if row.split() and row.split()[0] == name)
        assert line.split()[1:3] == [f"{t:.3f}", f"{m.normalized[name]:.3f}"]
    # the same files as generate, and the design passes the audit
    from cartonist.exchange import FORMATS, default_filename
    for fmt in FORMATS:
        assert (out / default_filename(fmt)).stat().st_size > 0
    d = load_design(out / "design.json")
    assert d == m.design and (d.seed == sp.seeds[m.index] if m.style is None else d.seed is None)
    assert audit(build_pattern(d)).ok
    r = run("audit", str(out / "design.json"))
    assert r.returncode == 0, r.stdout


def test_pick_json(space_file, tmp_path, capsys):
    out = tmp_path / "j"
    assert main(["pick", str(space_file), "--ease", "0.9", "--target", "stability=0.1",
                 "--weights", "ease=2,stability=0.5", "--json", "--formats", "svg", "-o", str(out)]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got) == {"target", "distance", "standard", "properties", "design"}
    assert got["target"] == {"ease": 0.9, "stability": 0.1}
    sp = DesignSpace.load(space_file)
    m = sp.query({"ease": 0.9, "stability": 0.1}, {"ease": 2.0, "stability": 0.5})[0]
    assert got["distance"] == pytest.approx(m.distance, abs=1e-12)
    assert got["properties"]["raw"] == m.raw and got["properties"]["normalized"] == m.normalized
    assert Design.from_dict(got["design"]) == m.design
    assert sorted(p.name for p in out.iterdir()) == ["design.json", "pattern.svg"]


def test_pick_refine_is_closer_and_audited(space_file, tmp_path, capsys, tabs_metric):
    out = tmp_path / "r"
    target = ["--efficiency", "0.55", "--ease", "0.45", "--stability", "0.5"]
    assert main(["pick", str(space_file), *target, "--json", "--formats", "fold", "-o", str(tmp_path / "n")]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["pick", str(space_file), *target, "--refine", "--json", "--formats", "fold", "-o", str(out)]) == 0
    refined = json.loads(capsys.readouterr().out)
    assert plain["distance"] > 0.01 and refined["distance"] < plain["distance"] / 4
    assert refined["design"]["seed"] is None
    assert audit(build_pattern(load_design(out / "design.json"))).ok


def test_custom_metric_is_selectable_in_pick_and_table(space_file, tmp_path, capsys):
    sp = DesignSpace.load(space_file)
    j = sp.metric_names.index("tabs")
    assert main(["pick", str(space_file), "--target", "tabs=1", "--json", "--formats", "svg",
                 "-o", str(tmp_path / "t")]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["properties"]["raw"]["tabs"] == sp.raw[:, j].min() and got["distance"] == 0.0
    d = Design.from_dict(got["design"])
    assert sum(1 for m in d.mechanisms if m.type == "glue_tab") == sp.raw[:, j].min()


def test_table_prints_every_design(space_file, capsys):
    assert main(["table", str(space_file)]) == 0
    rows = list(csv.reader(io.StringIO(capsys.readouterr().out)))
    sp = DesignSpace.load(space_file)
    names = sp.metric_names
    head = rows[0]
    assert head[:5] == ["id", "seed", "net", "mechanisms", "assembly"]
    assert head[-2 * len(names):] == [*names, *(f"{n}_norm" for n in names)]
    first = len(head) - 2 * len(names)  # the metrics come last (a style column may come before them)
    assert len(rows) == len(sp) + 1
    for i, row in enumerate(rows[1:]):
        d = sp.design(i)
        seed = "" if d.seed is None else str(d.seed)
        assert row[:5] == [str(i), seed, str(d.net), ";".join(m.type for m in d.mechanisms), sp.assembly(i)]
        assert row[6] == (sp.standard(i) or "") and (seed == "") == (sp.standard(i) is not None)
        vals = np.array(row[first:], float)
        assert np.array_equal(vals[: len(names)], sp.raw[i]) and np.array_equal(vals[len(names):], sp.normalized[i])


def test_command_defaults_are_the_library_defaults():
    from cartonist.cli.commands import space as cmd
    from cartonist.space import refine as space_refine
    from cartonist.space import space

    assert (cmd.METRIC_THRESHOLD, cmd.GEOMETRY_THRESHOLD, cmd.REFINE_THRESHOLD) == (
        space.METRIC_THRESHOLD, space.GEOMETRY_THRESHOLD, space_refine.REFINE_THRESHOLD)
    r = run("space", "--help")
    assert f"default {space.METRIC_THRESHOLD}" in r.stdout and f"default {space.GEOMETRY_THRESHOLD}" in r.stdout
    r = subprocess.run([sys.executable, "-c", "import sys; from cartonist.cli.main import build_parser; build_parser(); "
                        "print(sorted(m for m in sys.modules "
                        "if m.startswith('cartonist.space.space') or m == 'cartonist.checks.metrics'))"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.stdout.strip() == "[]", r.stdout  # the parser imports none of them


def test_table_into_a_closed_pipe(space_file):
    r = subprocess.run(f"{sys.executable} -m cartonist table {space_file} | head -2", shell=True, capture_output=True,
                       text=True, cwd=ROOT, timeout=120)
    assert r.stdout.count("\n") == 2 and "Traceback" not in r.stderr


@pytest.mark.parametrize("args, match", [
    (["pick", "{f}", "--efficiency", "1.5"], "[0, 1]"),
    (["pick", "{f}", "--efficiency", "nan"], "[0, 1]"),
    (["pick", "{f}", "--efficiency", "-0"], None),  # -0.0 is in [0, 1]: fine
    (["pick", "{f}", "--ease", "x"], "number"),
    (["pick", "{f}"], "at least one target"),
    (["pick", "{f}", "--weakest", "0.5"], "has no metric weakest"),
    (["pick", "{f}", "--target", "nope=0.5"], "has no metric nope"),
    (["pick", "{f}", "--target", "ease"], "NAME=VALUE"),
    (["pick", "{f}", "--target", "ease=0.5", "--ease", "0.2"], "given twice"),
    (["pick", "{f}", "--ease", "0.5", "--weights", "stability=1"], "has no target"),
    (["pick", "{f}", "--ease", "0.5", "--weights", "ease=-1"], ">= 0"),
    (["pick", "{f}", "--ease", "0.5", "--weights", "ease=0"], "positive"),
    (["pick", "{f}", "--ease", "0.5", "--refine-threshold", "inf"], "must be a number"),
    (["pick", "{missing}", "--ease", "0.5"], "does not exist"),
    (["pick", "{bad}", "--ease", "0.5"], "not a Cartonist space file"),
    (["pick", "{f}", "--ease", "0.5", "-o", "{f}"], "not a folder"),
    (["table", "{bad}"], "not a Cartonist space file"),
    (["table", "{dir}"], "a directory, not a regular file"),
    (["space", "120x80", "-o", "{new}"], "LxWxH"),
    (["space", "120x80x50", "-n", "0", "-o", "{new}"], "positive integer"),
    (["space", "120x80x50", "-n", "20", "-o", "{dir}"], "is a folder"),
    (["space", "120x80x50", "-n", "20", "-o", "{new}", "--metric", "x=nomodule_zz:f"], "cannot import"),
    (["space", "120x80x50", "-n", "20", "-o", "{new}", "--metric", "Bad=math:sqrt"], "lower-case"),
    (["space", "120x80x50", "-n", "20", "-o", "{new}", "--metrics", "efficiency,nope"], "unknown metric"),
    (["space", "120x80x50", "-n", "20", "-o", "{new}", "--ease-weight", "tabs=2"], "step kind"),
    (["space", "120x80x50", "-n", "20", "-o", "{new}", "--ease-weight", "trunk=-2"], ">= 0"),
    (["space", "100x80x50", "-n", "20", "-o", "{f}"], "other dims"),
])
def test_bad_input_exits_2_with_one_line(space_file, tmp_path, capsys, args, match):
    bad = tmp_path / "bad.ctn"
    bad.write_text("not a space\n" * 20)
    subs = {"f": str(space_file), "missing": str(tmp_path / "missing.ctn"), "bad": str(bad), "dir": str(tmp_path),
            "new": str(tmp_path / "new.ctn")}
    before = space_file.read_bytes()
    rc = main([a.format(**subs) for a in args] + (["-o", str(tmp_path / "o")] if args[0] == "pick" and "-o" not in args else []))
    err = capsys.readouterr().err
    if match is None:
        assert rc == 0
        return
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("cartonist: error:") and match in err
    assert not (tmp_path / "o").exists() and not (tmp_path / "new.ctn").exists()
    assert space_file.read_bytes() == before


def test_space_ctrl_c_keeps_samples_and_continues(space_file, tmp_path):
    path = tmp_path / "i.ctn"
    partial = tmp_path / "i.ctn.partial"
    args = ["space", "120x80x50", "-n", "80", "-o", str(path), "--seed", "500", "--chunk", "2", "--processes", "2",
            "--metric", "tabs=tests.test_space_cli:slow_tab_count:min"]
    proc = subprocess.Popen([sys.executable, "-m", "cartonist", *args, "--no-progress"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def count():
        try:
            conn = sqlite3.connect(f"file:{partial}?mode=ro", uri=True)
            try:
                return conn.execute("SELECT count(*) FROM samples").fetchone()[0]
            finally:
                conn.close()
        except sqlite3.Error:
            return 0

    deadline = time.monotonic() + 120
    while count() < 10 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None and not path.exists(), "the build ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "interrupted" in err and "run the same command again" in err and "Traceback" not in err
    kept = count()
    assert 10 <= kept < 80 and not path.exists()
    r = run(*args)
    assert r.returncode == 0, r.stderr
    assert not partial.exists()
    assert run("table", str(path)).stdout == run("table", str(space_file)).stdout


def test_a_smaller_n_never_drops_samples_silently(space_file, tmp_path):
    path = tmp_path / "copy.ctn"
    path.write_bytes(space_file.read_bytes())
    before = path.read_bytes()
    r = run("space", "120x80x50", "-n", "40", "-o", str(path), "--seed", "500", "--processes", "1",
            "--metric", "tabs=tests.test_space_cli:tab_count:min")
    assert r.returncode == 2 and "already holds a space of 80 samples" in r.stderr and "overwrite" in r.stderr
    assert path.read_bytes() == before and not (tmp_path / "copy.ctn.partial").exists()


def test_a_box_with_no_valid_design_leaves_no_file(tmp_path):
    r = run("space", "1x1x1", "-n", "4", "-o", str(tmp_path / "s.ctn"), "--processes", "1")
    assert r.returncode == 2 and "no sample succeeded" in r.stderr
    assert list(tmp_path.iterdir()) == []
