"""The design space: acceptance, normalization, queries, files, resuming, refinement."""

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cartonist import Design, synthesize
from cartonist.checks import metrics as M
from cartonist.checks.audit import audit
from cartonist.mechanisms import fold_kinds
from cartonist.space import file as sf
from cartonist.space import space as S
from cartonist.space.space import DesignSpace
from cartonist.styles import STYLES, style_pattern

DIMS = (120, 80, 50)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def panel_count(pattern) -> float:
    """A registry metric (lower is better here), importable by worker processes."""
    return float(len(pattern.panels))


# -- spaces made of numbers only, for the query and normalization tests ------------
def fake_space(raw, higher=None, names=None):
    raw = np.asarray(raw, float)
    m = raw.shape[1]
    names = names or [f"m{j}" for j in range(m)]
    higher = [True] * m if higher is None else list(higher)
    meta = {"dims": {"length": 120.0, "width": 80.0, "height": 50.0}, "seed": 0, "n": len(raw),
            "metrics": [{"name": n, "higher_is_better": h, "description": ""} for n, h in zip(names, higher)],
            "ease_weights": {k: 1.0 for k in fold_kinds()}}
    rows = [sf.Row(i, "{}", f"t{i % 7}", json.dumps(r.tolist()), None, 1) for i, r in enumerate(raw)]
    return DesignSpace(meta, rows)


def brute_normalize(raw, higher):
    out = np.empty_like(raw)
    for j in range(raw.shape[1]):
        lo, hi = raw[:, j].min(), raw[:, j].max()
        for i in range(len(raw)):
            if hi == lo:
                out[i, j] = 0.5
            else:
                x = (raw[i, j] - lo) / (hi - lo)
                out[i, j] = x if higher[j] else 1 - x
    return out


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 300), m=st.integers(1, 5))
def test_normalization_matches_brute_force(seed, n, m):
    rng = np.random.default_rng(seed)
    raw = rng.normal(size=(n, m)) * rng.uniform(0.1, 1e6, size=m) + rng.uniform(-1e6, 1e6, size=m)
    if m > 1 and rng.random() < 0.3:
        raw[:, 1] = 42.0  # a constant column
    higher = rng.random(m) < 0.6
    sp = fake_space(raw, higher)
    np.testing.assert_allclose(sp.normalized, brute_normalize(raw, higher), rtol=0, atol=1e-12)
    assert sp.normalized.min() >= 0 and sp.normalized.max() <= 1
    for j in range(m):
        if raw[:, j].max() > raw[:, j].min():
            best = raw[:, j].argmax() if higher[j] else raw[:, j].argmin()
            assert sp.normalized[best, j] == 1.0
    # the space's normalization of raw values agrees with its rows
    i = int(rng.integers(n))
    back = sp.normalize_raw(dict(zip(sp.metric_names, raw[i])))
    assert list(back.values()) == pytest.approx(sp.normalized[i].tolist(), abs=1e-12)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 400), k=st.integers(1, 6))
def test_nearest_neighbours_match_brute_force(seed, n, k):
    rng = np.random.default_rng(seed)
    m = 3 + int(rng.integers(2))
    raw = rng.uniform(-5, 5, size=(n, m)) ** 3
    sp = fake_space(raw, rng.random(m) < 0.5)
    cols = sorted(rng.choice(m, size=int(rng.integers(1, m + 1)), replace=False).tolist())
    target = {sp.metric_names[c]: float(rng.choice([rng.random(), 0.0, 1.0])) for c in cols}
    weights = None
    w = np.ones(len(cols))
    if rng.random() < 0.5:
        w = rng.uniform(0, 3, size=len(cols))
        w[0] = max(w[0], 0.1)
        weights = {sp.metric_names[c]: float(x) for c, x in zip(cols, w)}
    k = min(k, n)
    got = sp.query(target, weights, k=k)
    t = np.array(list(target.values()))
    d = np.sqrt((((sp.normalized[:, cols] - t) ** 2) * w).sum(axis=1))
    order = np.argsort(d, kind="stable")
    assert [g.distance for g in got] == pytest.approx(d[order[:k]].tolist(), abs=1e-12)
    for g in got:  # ties may come in any order: the distance decides
        assert d[g.index] == pytest.approx(g.distance, abs=1e-12)
        assert list(g.raw.values()) == raw[g.index].tolist()
        assert list(g.normalized.values()) == sp.normalized[g.index].tolist()
        assert g.target == target


def test_a_target_nobody_reaches_still_gets_the_closest():
    # every design is low in m0 and m1 together: (1, 1) is infeasible
    raw = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.2, 0.3]])
    sp = fake_space(raw)
    best = sp.query({"m0": 1.0, "m1": 1.0})[0]
    assert best.index == 2 and best.distance == pytest.approx(math.sqrt(0.5))
    assert sp.query({"m0": 1.0})[0].index == 1
    assert sp.query({"m0": 1.0, "m1": 1.0}, {"m0": 0.0, "m1": 1.0})[0].index == 0


@pytest.mark.parametrize("target, weights, k, match", [
    ({}, None, 1, "non-empty"),
    ({"nope": 0.5}, None, 1, "unknown metric"),
    ({"m0": 1.5}, None, 1, r"\[0, 1\]"),
    ({"m0": -0.1}, None, 1, r"\[0, 1\]"),
    ({"m0": float("nan")}, None, 1, "finite"),
    ({"m0": float("inf")}, None, 1, "finite"),
    ({"m0": True}, None, 1, "finite"),
    ({"m0": "0.5"}, None, 1, "finite"),
    ({"m0": 0.5}, {"m1": 1.0}, 1, "no target"),
    ({"m0": 0.5}, {"m0": -1.0}, 1, ">= 0"),
    ({"m0": 0.5}, {"m0": 0.0}, 1, "positive"),
    ({"m0": 0.5}, None, 0, "k must"),
    ({"m0": 0.5}, None, 99, "k must"),
    ({"m0": 0.5}, None, 1.5, "k must"),
    ({"m0": 0.5}, None, True, "k must"),
    (["m0"], None, 1, "mappings"),
    ({"m0": 0.5}, [("m0", 1.0)], 1, "mappings"),
    ({"m0": 0.5}, {"m0": [1.0]}, 1, ">= 0"),
])
def test_bad_queries_raise_value_error(target, weights, k, match):
    sp = fake_space(np.random.default_rng(0).random((10, 2)))
    sp.query({"m0": 0.5})  # a cached plan must not skip the checks
    with pytest.raises(ValueError, match=match):
        sp.query(target, weights, k=k)
    with pytest.raises(ValueError, match=match):  # twice: the second time from the cache
        sp.query(target, weights, k=k)


# -- acceptance -------------------------------------------------------------------------
def brute_accept(points, topos, geo, dt, gt):
    acc = []
    for i in range(len(points)):
        similar = any(topos[j] == topos[i] and math.sqrt(sum((a - b) ** 2 for a, b in zip(geo[i], geo[j])) / len(geo[i]))
                      <= gt for j in acc)
        near = any(math.dist(points[i], points[j]) <= dt for j in acc)
        if not (similar and near):
            acc.append(i)
    return acc


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 120))
def test_acceptance_matches_the_rule(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 3))
    topos = [f"t{int(x)}" for x in rng.integers(0, 4, size=n)]
    geo = [rng.random(5) for _ in range(n)]
    for i in range(1, n):  # near duplicates, in shape or in properties or both
        if rng.random() < 0.4:
            j = int(rng.integers(i))
            if rng.random() < 0.7:
                topos[i], geo[i] = topos[j], geo[j] + rng.normal(0, 0.03, 5)
            if rng.random() < 0.7:
                pts[i] = pts[j] + rng.normal(0, 0.02, 3)
    dt, gt = float(rng.uniform(0, 0.1)), float(rng.uniform(0, 0.1))
    keep = S.accept_samples(pts, topos, geo, dt, gt)
    assert np.nonzero(keep)[0].tolist() == brute_accept(pts, topos, geo, dt, gt)
    assert keep[0]


def test_acceptance_rejects_only_a_shape_and_property_duplicate():
    pts = np.array([[0.1, 0.1], [0.1, 0.1005], [0.1, 0.1005], [0.9, 0.9]])
    topos = ["a", "a", "b", "a"]
    geo = [np.zeros(4), np.full(4, 0.01), np.zeros(4), np.zeros(4)]
    assert S.accept_samples(pts, topos, geo, 0.01, 0.05).tolist() == [True, False, True, True]
    # with no geometry tolerance every sample is a new shape
    assert S.accept_samples(pts, topos, geo, 0.01, 0.0).tolist() == [True, True, True, True]


def test_topology_and_geometry_of_a_design():
    p = synthesize(DIMS, seed=7)
    key = S.topology_key(p.design)
    assert key == S.topology_key(p.design.to_dict())
    assert key.startswith(f"net {p.design.net} | ")
    for m in p.design.mechanisms:
        assert f"{m.type}@{m.face}/{m.edge}" in key
    g = S.geometry_vector(p.design)
    assert len(g) == sum(len(m.params) for m in p.design.mechanisms)
    assert np.all((g >= -1e-9) & (g <= 1 + 1e-9))
    # only continuous parameters change: same topology, different geometry
    m0 = p.design.mechanisms[-1]
    params = dict(m0.params)
    k = next(iter(params))
    params[k] *= 1.01
    d2 = Design(p.design.dims, p.design.creases, p.design.mechanisms[:-1] + (m0.with_params(params),))
    assert S.topology_key(d2) == key and not np.allclose(S.geometry_vector(d2), g)


def test_tongue_is_part_of_the_topology():
    keys = {}
    for seed in range(80):
        d = synthesize(DIMS, seed=seed).design
        for m in d.mechanisms:
            if m.type == "tuck_and_tongue":
                keys[m.param_dict["tongue_width"] > 0] = S.topology_key(d)
    assert "+tongue" in keys[True] and "+tongue" not in keys[False]


# -- real spaces ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def built(tmp_path_factory):
    path = tmp_path_factory.mktemp("space") / "s.ctn"
    sp = DesignSpace.build(DIMS, n=60, seed=100, workers=2, path=path, progress=False)
    return sp, path


def test_build_evaluates_every_seed(built):
    sp, path = built
    assert path.is_file() and not path.with_name(path.name + ".partial").exists()
    assert sp.n_samples == 60 and sp.n_failed == 0 and sp.n_accepted + sp.n_rejected == 60
    assert len(sp) == sp.n_accepted + len(sp.standards) and sp.standards == tuple(STYLES)
    assert sp.metric_names == M.DEFAULT_METRICS
    sampled = sp.seeds[:sp.n_accepted].tolist()
    assert sampled == sorted(sampled) and set(sampled) <= set(range(100, 160))
    for i in (0, sp.n_accepted // 2, sp.n_accepted - 1):
        p = synthesize(DIMS, seed=int(sp.seeds[i]))
        assert sp.design(i) == p.design and sp.design(i).seed == sp.seeds[i]
        assert sp.raw[i].tolist() == list(M.evaluate(p, M.DEFAULT_METRICS).values())
        assert sp.topologies[i] == S.topology_key(p.design)
    assert sp.raw.shape == sp.normalized.shape == (len(sp), 3)
    assert not sp.raw.flags.writeable and not sp.normalized.flags.writeable
    assert len(sp.designs) == len(sp) and sp.designs[-1] == sp.design(len(sp) - 1)
    assert sp.pattern(0).design == sp.design(0)
    assert "60 samples" in sp.summary()


def test_save_load_round_trip(built, tmp_path):
    sp, path = built
    again = DesignSpace.load(path)
    copy = tmp_path / "copy.ctn"
    again.save(copy)
    for other in (again, DesignSpace.load(copy)):
        assert other.metric_names == sp.metric_names and other.dims == sp.dims
        assert np.array_equal(other.raw, sp.raw) and np.array_equal(other.normalized, sp.normalized)
        assert other.seeds.tolist() == sp.seeds.tolist() and other.topologies == sp.topologies
        assert [other.design_json(i) for i in range(len(other))] == [sp.design_json(i) for i in range(len(sp))]
        assert other.design(3) == sp.design(3)
        assert other.ease_weights == sp.ease_weights and other.n_samples == sp.n_samples
    t = {"efficiency": 0.7, "ease": 0.2, "stability": 0.9}
    assert again.query(t, k=3)[2].index == sp.query(t, k=3)[2].index
    # a saved file is a complete, checksummed SQLite database
    conn = sqlite3.connect(copy)
    assert conn.execute("PRAGMA application_id").fetchone()[0] == sf.APPLICATION_ID
    meta = {k: json.loads(v) for k, v in conn.execute("SELECT key, value FROM meta")}
    assert meta["format"] == "cartonist-space" and meta["version"] == 3 and meta["complete"] is True
    assert meta["board"] == {"name": "fbb", "caliper": 0.45, "grain": None}
    assert conn.execute("SELECT count(*) FROM samples").fetchone()[0] == 60


def test_build_is_deterministic_in_memory_and_single_process(built):
    sp, _ = built
    one = DesignSpace.build(DIMS, n=60, seed=100, workers=1, progress=False)
    assert np.array_equal(one.raw, sp.raw) and one.seeds.tolist() == sp.seeds.tolist()


def test_extending_a_finished_space_equals_building_it_at_once(built, tmp_path):
    sp, _ = built
    path = tmp_path / "grow.ctn"
    small = DesignSpace.build(DIMS, n=25, seed=100, workers=2, path=path, progress=False)
    assert small.n_samples == 25
    grown = DesignSpace.build(DIMS, n=60, seed=100, workers=2, path=path, progress=False)
    assert np.array_equal(grown.raw, sp.raw) and grown.seeds.tolist() == sp.seeds.tolist()
    # nothing to do: the file is returned as is
    same = DesignSpace.build(DIMS, n=60, seed=100, workers=2, path=path, progress=False)
    assert np.array_equal(same.raw, sp.raw)


def test_other_options_are_refused_unless_overwrite(built, tmp_path):
    _, path = built
    with pytest.raises(ValueError, match="other dims"):
        DesignSpace.build((100, 80, 50), n=60, seed=100, path=path, progress=False)
    with pytest.raises(ValueError, match="other seed"):
        DesignSpace.build(DIMS, n=60, seed=1, path=path, progress=False)
    with pytest.raises(ValueError, match="other metrics"):
        DesignSpace.build(DIMS, n=60, seed=100, path=path, progress=False, metrics=("efficiency",))
    p2 = tmp_path / "o.ctn"
    p2.write_bytes(path.read_bytes())
    sp = DesignSpace.build(DIMS, n=10, seed=5, workers=1, path=p2, progress=False, overwrite=True)
    assert DesignSpace.load(p2).seeds.tolist() == sp.seeds.tolist() and sp.n_samples == 10


@pytest.mark.parametrize("kw, match", [
    ({"n": 0}, "n must"), ({"n": 2.5}, "n must"), ({"seed": -1}, "seed"), ({"workers": 0}, "workers"),
    ({"metrics": ()}, "metrics"), ({"metrics": ("efficiency", "efficiency")}, "repeat"),
    ({"metrics": ("nope",)}, "unknown metric"), ({"ease_weights": {"tabs": 1}}, "step kind"),
    ({"metric_threshold": -1}, "threshold"), ({"chunk": 0}, "chunk"),
])
def test_bad_build_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        DesignSpace.build(DIMS, **{"n": 5, "progress": False, **kw})
    with pytest.raises(ValueError):
        DesignSpace.build((0, 1, 1), n=5, progress=False)


def test_registered_metrics_flow_through_the_space(tmp_path):
    M.register_metric("panels", panel_count, higher_is_better=False, description="panel count")
    try:
        sp = DesignSpace.build(DIMS, n=24, seed=3, workers=2, path=tmp_path / "c.ctn", progress=False,
                               metrics=("efficiency", "panels", "weakest"), ease_weights={"glue_tab": 2.0})
        assert sp.metric_names == ("efficiency", "panels", "weakest")
        j = sp.metric_names.index("panels")
        counts = [len(synthesize(DIMS, seed=int(s)).panels) for s in sp.seeds[:sp.n_accepted]]
        counts += [len(style_pattern(name, DIMS).panels) for name in sp.standards]
        assert sp.raw[:, j].tolist() == counts
        assert not sp.metrics[j].higher_is_better
        fewest = int(np.argmin(counts))
        assert sp.normalized[fewest, j] == 1.0  # lower is better: the fewest panels is best
        got = sp.query({"panels": 1.0})[0]
        assert got.raw["panels"] == min(counts) and got.distance == 0.0
        assert sp.ease_weights["glue_tab"] == 2.0
        loaded = DesignSpace.load(tmp_path / "c.ctn")
        assert loaded.metric_names == sp.metric_names and not loaded.metrics[j].higher_is_better
    finally:
        M.unregister_metric("panels")


def test_a_failing_metric_is_recorded_per_sample():
    calls = []

    def flaky(pattern):
        calls.append(1)
        if pattern.design.seed is None or pattern.design.seed % 2:
            raise RuntimeError("odd seed" if pattern.design.seed is not None else "not a sample")
        return 1.0

    M.register_metric("flaky", flaky)
    try:
        sp = DesignSpace.build(DIMS, n=6, seed=0, workers=1, progress=False, metrics=("flaky",))
        assert sp.n_failed == 3 and sorted(sp.seeds.tolist()) == [0, 2, 4] and sp.standards == ()
        bad = [r for r in sp._rows if not r.ok]
        assert all("odd seed" in r.error for r in bad if r.style is None) and len(bad) == 3 + len(STYLES)
        assert all("RuntimeError: not a sample" in r.error for r in bad if r.style is not None)
        M.register_metric("flaky", lambda p: 1 / 0, replace=True)
        with pytest.raises(ValueError, match="no sample succeeded"):
            DesignSpace.build(DIMS, n=3, seed=0, workers=1, progress=False, metrics=("flaky",))
    finally:
        M.unregister_metric("flaky")


# -- damaged files ---------------------------------------------------------------------------
def _damaged(path, tmp_path):
    data = path.read_bytes()
    cases = {
        "empty": b"",
        "text": b"this is not a space file\n" * 10,
        "half": data[: len(data) // 2],
        "header only": data[:100],
        "cut short by one page": data[:-4096],
        "zeroed middle": data[:4096] + b"\0" * 8192 + data[4096 + 8192:],
    }
    # a digit of a stored metric changed: SQLite is fine, the checksum is not
    i = data.index(b"[0.")
    cases["tampered value"] = data[:i + 3] + bytes([((data[i + 3] - 48 + 1) % 10) + 48]) + data[i + 4:]
    out = {}
    for name, blob in cases.items():
        p = tmp_path / (name.replace(" ", "_") + ".ctn")
        p.write_bytes(blob)
        out[name] = p
    return out


def test_damaged_and_truncated_files_raise_clear_errors(built, tmp_path):
    _, path = built
    for name, p in _damaged(path, tmp_path).items():
        with pytest.raises(ValueError) as e:
            DesignSpace.load(p)
        msg = str(e.value)
        assert str(p) in msg and "\n" not in msg, name
        assert any(w in msg for w in ("not a Cartonist space file", "damaged", "truncated")), (name, msg)


def test_other_files_raise_clear_errors(built, tmp_path):
    _, path = built
    with pytest.raises(ValueError, match="no such file"):
        DesignSpace.load(tmp_path / "missing.ctn")
    with pytest.raises(ValueError, match="a directory, not a regular file"):
        DesignSpace.load(tmp_path)
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE t(x)").connection.commit()
    with pytest.raises(ValueError, match="not a Cartonist space file"):
        DesignSpace.load(other)
    for key, value, match in (("version", 4, "unsupported space file version 4"),
                              ("board", {"caliper": -1}, "damaged space file \\(board: caliper must be"),
                              ("complete", False, "unfinished build"),
                              ("n", "many", "damaged"),
                              ("metrics", [], "damaged")):
        p = tmp_path / f"meta_{key}.ctn"
        p.write_bytes(path.read_bytes())
        conn = sqlite3.connect(p)
        conn.execute("UPDATE meta SET value = ? WHERE key = ?", (json.dumps(value), key))
        conn.commit()
        conn.close()
        with pytest.raises(ValueError, match=match):
            DesignSpace.load(p)
    # a design rewritten with a matching checksum is still validated when used
    p = tmp_path / "forged.ctn"
    p.write_bytes(path.read_bytes())
    meta, rows = sf.read(p)
    first = next(r for r in rows if r.accepted)
    d = json.loads(first.design)
    d["mechanisms"][0]["params"][next(iter(d["mechanisms"][0]["params"]))] = -5.0
    rows = [replace(r, design=json.dumps(d)) if r is first else r for r in rows]
    sf.write(p, {k: v for k, v in meta.items() if k not in ("checksum", "complete")}, rows)
    forged = DesignSpace.load(p)
    with pytest.raises(ValueError, match="design 0 of the space"):
        forged.design(0)


# -- resuming after a real interruption --------------------------------------------------
# The child slows each evaluation down (the forked workers inherit the patch), so the
# signal always lands mid-build however fast the machine is.
BUILD = textwrap.dedent("""
    import sys, time
    import cartonist.space.space as S
    real = S.evaluate_seed
    S.evaluate_seed = lambda *a: (time.sleep(0.05), real(*a))[1]
    from cartonist.space.space import DesignSpace
    DesignSpace.build((120, 80, 50), n=int(sys.argv[2]), seed=100, workers=2, path=sys.argv[1],
                      progress=False, chunk=2)
""")


def _count(partial):
    try:
        conn = sqlite3.connect(f"file:{partial}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT count(*) FROM samples").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_resume_after_a_real_interruption(built, tmp_path, sig, monkeypatch):
    sp, _ = built
    path = tmp_path / "r.ctn"
    partial = tmp_path / "r.ctn.partial"
    proc = subprocess.Popen([sys.executable, "-c", BUILD, str(path), "60"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _count(partial) < 12 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None and not path.exists(), "the build ended before it could be interrupted"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0, err
    assert not path.exists() and partial.exists()
    kept = _count(partial)
    assert 12 <= kept < 60
    with pytest.raises(ValueError, match="unfinished build"):
        DesignSpace.load(partial)
    # the workers went with it
    time.sleep(1.5)
    ps = subprocess.run(["ps", "-eo", "pid,ppid,args"], capture_output=True, text=True).stdout
    assert not [line for line in ps.splitlines() if str(path) in line]
    # continuing evaluates only the missing seeds, and ends where one run would
    seen = []
    from cartonist.space import build as space_build

    real = space_build.evaluate_seed
    monkeypatch.setattr(space_build, "evaluate_seed", lambda d, s, n, w, b=None, o=None: seen.append(s) or real(d, s, n, w, b, o))
    done = DesignSpace.build(DIMS, n=60, seed=100, workers=1, path=path, progress=False)
    assert len(seen) == 60 - kept and len(set(seen)) == len(seen)
    assert path.exists() and not partial.exists()
    assert np.array_equal(done.raw, sp.raw) and done.seeds.tolist() == sp.seeds.tolist()
    assert [done.design_json(i) for i in range(len(done))] == [sp.design_json(i) for i in range(len(sp))]


# -- refinement --------------------------------------------------------------------------------
def test_refine_returns_a_closer_valid_design(built):
    sp, _ = built
    held = synthesize(DIMS, seed=10**9)  # not in the space
    raw = M.evaluate(held, sp.metric_names)
    target = {k: min(1.0, max(0.0, v)) for k, v in sp.normalize_raw(raw).items()}
    nearest = sp.query(target)[0]
    assert not nearest.refined and nearest.distance > 0.01
    best = sp.query(target, refine=True)[0]
    assert best.refined and best.index is None and best.source is not None
    assert best.distance < nearest.distance / 4
    # a valid design of one of the nearest topologies, audited, with its real metrics
    d = best.design
    assert d.problems() == [] and d.seed is None
    assert S.topology_key(d) in sp.topologies
    assert audit(best.pattern).ok
    again = M.evaluate(best.pattern, sp.metric_names, sp.ease_weights)
    assert list(again.values()) == pytest.approx(list(best.raw.values()), rel=1e-9)
    dist = math.sqrt(sum((sp.normalize_raw(again)[k] - t) ** 2 for k, t in target.items()))
    assert dist == pytest.approx(best.distance, rel=1e-6)
    assert Design.from_json(d.to_json()) == d
    # weights count in the refined distance too
    w = {"efficiency": 4.0, "ease": 1.0, "stability": 1.0}
    wb = sp.query(target, w, refine=True)[0]
    assert wb.distance < sp.query(target, w)[0].distance


def test_refine_keeps_the_nearest_when_it_is_close_enough(built):
    sp, _ = built
    i = 5
    target = dict(zip(sp.metric_names, sp.normalized[i].tolist()))
    got = sp.query(target, refine=True)[0]
    assert not got.refined and got.index == i and got.distance == 0.0
    with pytest.raises(ValueError, match="threshold"):
        sp.query(target, refine=True, threshold=-1)
