"""Design spaces at scale: the streaming acceptance, the cached index, lazy designs, and builds on a
real Dask cluster (a LocalCluster, and a `dask scheduler` with two `dask worker` processes), with a
worker killed in the middle of a build.

Every cluster listens on 127.0.0.1 only. No Dask object is mocked.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import threading
import time
from collections.abc import Iterator

import numpy as np
import psutil
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cartonist.cli.main import main
from cartonist.explorer.scatter import MAX_DRAWN, Scatter
from cartonist.scale.acceptance import accept_grouped, close_pairs, group_geometry
from cartonist.scale.executor import Executor
from cartonist.space import file as sf
from cartonist.space import index as si
from cartonist.space.accept import accept_samples, geometry_vector, normalize
from cartonist.space.space import DesignSpace
from tests.test_scale_executor import ExternalCluster

DIMS = (120, 80, 50)


# -- acceptance -------------------------------------------------------------------------------------
def brute_accept(points, topos, geo, dt, gt) -> list[int]:
    acc: list[int] = []
    for i in range(len(points)):
        similar = any(topos[j] == topos[i] and len(geo[j]) == len(geo[i]) and (
            not len(geo[i]) or math.sqrt(sum((a - b) ** 2 for a, b in zip(geo[i], geo[j])) / len(geo[i])) <= gt)
            for j in acc)
        near = any(math.dist(points[i], points[j]) <= dt for j in acc)
        if not (similar and near):
            acc.append(i)
    return acc


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 160), d=st.integers(0, 6), dup=st.floats(0, 0.9))
def test_grouped_acceptance_takes_the_rule_s_decisions(seed, n, d, dup):
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 3))
    topos = [f"t{int(x)}" for x in rng.integers(0, 3, size=n)]
    geo = [rng.random(d if rng.random() < 0.9 else d + 1) for _ in range(n)]
    for i in range(1, n):  # near duplicates in shape, in properties, both, and exact copies
        if rng.random() < dup:
            j = int(rng.integers(i))
            if rng.random() < 0.7:
                topos[i] = topos[j]
                geo[i] = geo[j] + (rng.normal(0, 0.03, len(geo[j])) if rng.random() < 0.7 else 0.0)
            if rng.random() < 0.7:
                pts[i] = pts[j] + (rng.normal(0, 0.02, 3) if rng.random() < 0.7 else 0.0)
    dt, gt = float(rng.choice([0.0, rng.uniform(0, 0.1)])), float(rng.choice([0.0, rng.uniform(0, 0.1)]))
    keep = accept_grouped(pts, group_geometry(topos, geo), dt, gt)
    assert keep.tolist() == accept_samples(pts, topos, geo, dt, gt).tolist()
    assert np.flatnonzero(keep).tolist() == brute_accept(pts, topos, geo, dt, gt)


def test_close_pairs_finds_every_pair_within_the_radius():
    rng = np.random.default_rng(3)
    g = rng.random((700, 4))
    g[100] = g[7] + 0.001  # a few planted neighbours
    g[650] = g[100]
    r = 0.1
    d = np.sqrt(((g[:, None, :] - g[None, :, :]) ** 2).sum(axis=2))
    want = {(i, j) for i in range(len(g)) for j in range(i) if d[i, j] <= r}
    got = {(int(i), int(j)) for i, j in close_pairs(g, r)}
    assert want <= got and all(d[i, j] <= r * 1.001 for i, j in got)
    assert {(100, 7), (650, 7), (650, 100)} <= got


def test_acceptance_with_constant_metrics_and_identical_shapes():
    n = 300
    pts = np.full((n, 2), 0.5)  # every metric constant: every sample at one point
    topos = ["a"] * n
    geo = [np.zeros(3) if i % 2 else np.full(3, i / n) for i in range(n)]
    keep = accept_grouped(pts, group_geometry(topos, geo), 0.01, 0.05)
    assert keep.tolist() == accept_samples(pts, topos, geo, 0.01, 0.05).tolist()


# -- a real space: streaming finalize, cached index, lazy designs -------------------------------------
@pytest.fixture(scope="module")
def local(tmp_path_factory):
    path = tmp_path_factory.mktemp("local") / "s.ctn"
    sp = DesignSpace.build(DIMS, n=40, seed=300, workers=2, path=path, progress=False)
    return sp, path


def accepted_by_the_rule(meta: dict, samples) -> list[int]:
    """The accepted flag :func:`accept_samples` gives each of a file's successful ``samples``."""
    raw = np.array([json.loads(r.metrics) for r in samples])
    higher = np.array([m["higher_is_better"] for m in meta["metrics"]])
    pts = normalize(raw, raw.min(axis=0), raw.max(axis=0), higher)
    want = accept_samples(pts, [r.topology for r in samples], [geometry_vector(json.loads(r.design)) for r in samples],
                          meta["metric_threshold"], meta["geometry_threshold"])
    return want.astype(int).tolist()


def test_streamed_acceptance_matches_the_rule_on_a_real_space(local):
    _, path = local
    meta, rows = sf.read(path)
    ok = [r for r in rows if r.ok and r.style is None]  # the samples (the standards take no part)
    raw = np.array([json.loads(r.metrics) for r in ok])
    higher = np.array([m["higher_is_better"] for m in meta["metrics"]])
    pts = normalize(raw, raw.min(axis=0), raw.max(axis=0), higher)
    geo = [geometry_vector(json.loads(r.design)) for r in ok]
    for mt, gt in ((meta["metric_threshold"], meta["geometry_threshold"]), (0.5, 2.0)):
        want = accept_samples(pts, [r.topology for r in ok], geo, mt, gt)
        got = accept_grouped(pts, group_geometry([r.topology for r in ok], geo), mt, gt)
        assert got.tolist() == want.tolist()
    assert [r.accepted for r in ok] == accept_samples(pts, [r.topology for r in ok], geo, meta["metric_threshold"],
                                                      meta["geometry_threshold"]).astype(int).tolist()


def test_a_build_with_duplicates_stores_the_rule_s_decisions(local, tmp_path):
    """A working file whose last samples repeat the first ones: finishing it rejects exactly the repeats."""
    _, path = local
    out = tmp_path / "dup.ctn"
    partial = tmp_path / "dup.ctn.partial"
    partial.write_bytes(path.read_bytes())
    conn = sqlite3.connect(partial)
    rows = conn.execute("SELECT seed, design, topology, metrics, error FROM samples ORDER BY seed").fetchall()
    conn.executemany("INSERT INTO samples(seed, design, topology, metrics, error, accepted) VALUES (?, ?, ?, ?, ?, 0)",
                     [(seed + 40, design, topo, metrics, error) for seed, design, topo, metrics, error in rows[:15]])
    conn.executemany("UPDATE meta SET value = ? WHERE key = ?", [("60", "n"), ("false", "complete"), ("null", "checksum")])
    conn.commit()
    conn.close()
    sp = DesignSpace.build(DIMS, n=60, seed=300, workers=1, path=out, progress=False)  # nothing left to sample
    assert sp.n_samples == 60 and sp.n_rejected == 15 and sp.n_accepted == 45 and len(sp) == 50
    assert sp.seeds.tolist() == list(range(300, 340)) + list(range(355, 360)) + [-1, -2, -3, -4, -5]
    meta, stored = sf.read(out)
    assert [r.style for r in stored[60:]] == list(sp.standards) and all(r.accepted for r in stored[60:])
    stored = stored[:60]
    assert [r.accepted for r in stored] == accepted_by_the_rule(meta, stored)


def test_the_index_is_cached_next_to_the_file_and_used(local, monkeypatch):
    sp, path = local
    cache = si.index_path(path)
    assert cache.is_file() and cache.name == "s.ctn.index.npz"
    with np.load(cache, allow_pickle=False) as z:  # plain arrays only
        assert sorted(z.files) == ["assembly", "codes", "counts", "key", "raw", "seeds", "styles"]
        assert all(z[k].dtype != object for k in z.files)

    def no_scan(path):
        raise AssertionError("the cached index should have been used")

    monkeypatch.setattr(si, "scan", no_scan)
    again = DesignSpace.load(path)
    assert np.array_equal(again.raw, sp.raw) and again.seeds.tolist() == sp.seeds.tolist()
    assert again.assembly_codes.tolist() == sp.assembly_codes.tolist() and (again.assembly_codes >= 0).all()
    assert again._texts is None  # designs are read from the file when asked for
    assert again.design_json(3) == sp.design_json(3) and again.topologies[3] == sp.topologies[3]
    assert [s for _, s, _ in again.design_jsons()] == again.seeds.tolist()


def test_a_stale_or_damaged_index_is_rebuilt(local, tmp_path):
    _, path = local
    copy = tmp_path / "c.ctn"
    copy.write_bytes(path.read_bytes())
    assert not si.index_path(copy).exists()
    first = DesignSpace.load(copy)  # scanned, then cached
    cache = si.index_path(copy)
    assert cache.is_file()
    meta = sf.read_meta(copy)
    assert si.load_index(copy, meta) is not None
    os.utime(copy, ns=(time.time_ns(), time.time_ns() + 10**9))  # the file changed: the cache is stale
    assert si.load_index(copy, meta) is None
    assert np.array_equal(DesignSpace.load(copy).raw, first.raw)
    cache.write_bytes(b"PK\x03\x04 not a zip")
    assert si.load_index(copy, meta) is None
    assert np.array_equal(DesignSpace.load(copy).raw, first.raw)
    # a tampered sample in an uncached file is still found by the scan
    conn = sqlite3.connect(copy)
    conn.execute("UPDATE samples SET metrics = '[1,2,3]' WHERE seed = (SELECT min(seed) FROM samples)")
    conn.commit()
    conn.close()
    with pytest.raises(ValueError, match="checksum mismatch"):
        DesignSpace.load(copy)
    assert DesignSpace.load(path, cache=False).n_samples == 40


def test_a_loaded_space_saves_an_exact_copy(local, tmp_path):
    sp, path = local
    out = tmp_path / "saved.ctn"
    DesignSpace.load(path).save(out)
    meta, rows = sf.read(out)
    assert meta["checksum"] == sf.read_meta(path)["checksum"] and len(rows) == 40 + len(sp.standards)


def test_table_streams_the_designs(local, capsys):
    sp, path = local
    assert main(["table", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(sp) + 1
    assert lines[1].split(",")[1] == str(int(sp.seeds[0]))


def test_the_scatter_draws_a_subset_of_a_huge_space_and_picks_from_all():
    rng = np.random.default_rng(0)
    x = rng.random((MAX_DRAWN * 2 + 7, 3))
    x[-1] = (0.999, 0.001, 0.5)  # alone in its corner, and not among the drawn rows
    sc = Scatter(x, ["a", "b", "c"])
    assert len(sc._drawn) == MAX_DRAWN and len(x) - 1 not in set(np.flatnonzero((sc._drawn[:, None] == x[-1]).all(2)))
    fx, fy = sc.point_fraction(0, len(x) - 1)
    hit, _ = sc.pick(0, fx, fy)
    assert hit == len(x) - 1


# -- on a Dask cluster -----------------------------------------------------------------------------
def test_a_space_built_on_a_local_dask_cluster_equals_the_local_one(local, tmp_path):
    sp, path = local
    with Executor(2, cluster="local-dask") as ex:
        on_dask = DesignSpace.build(DIMS, n=40, seed=300, path=tmp_path / "d.ctn", progress=False, executor=ex,
                                    chunk=4)
    assert sf.read_meta(tmp_path / "d.ctn")["checksum"] == sf.read_meta(path)["checksum"]
    assert np.array_equal(on_dask.raw, sp.raw) and on_dask.seeds.tolist() == sp.seeds.tolist()
    with pytest.raises(ValueError, match="workers or an executor"):
        DesignSpace.build(DIMS, n=5, workers=2, executor=ex, progress=False)


@pytest.fixture(scope="module")
def external() -> Iterator[ExternalCluster]:
    cluster = ExternalCluster()
    try:
        cluster.worker_pids()
        yield cluster
    finally:
        cluster.close()


def _rows_in(partial) -> int:
    try:
        conn = sqlite3.connect(f"file:{partial}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT count(*) FROM samples").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def _kill_a_busy_worker_when(cluster: ExternalCluster, ready, killed: list[int]) -> threading.Thread:
    """In the background: once ``ready()``, SIGKILL a Dask worker process that is running a task."""
    def watch() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if ready():
                busy = [w for w, tasks in cluster.client.processing().items() if tasks]
                pids = cluster.client.run(os.getpid)
                if busy and busy[0] in pids:
                    killed.append(pids[busy[0]])
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return
            time.sleep(0.05)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


def test_space_on_a_scheduler_survives_a_killed_worker_and_resumes(local, external, tmp_path):
    sp, path = local
    out = tmp_path / "k.ctn"
    partial = tmp_path / "k.ctn.partial"
    killed: list[int] = []
    watcher = _kill_a_busy_worker_when(external, lambda: _rows_in(partial) >= 6, killed)
    with Executor(scheduler=external.address, connect_timeout=5) as ex:
        built = DesignSpace.build(DIMS, n=40, seed=300, path=out, progress=False, executor=ex, chunk=2)
    watcher.join(timeout=5)
    assert killed, "no worker was killed"
    assert not psutil.pid_exists(killed[0]) or psutil.Process(killed[0]).status() == psutil.STATUS_ZOMBIE
    # nothing lost, nothing twice: the same 40 samples as the local build, byte for byte in content
    meta, rows = sf.read(out)
    assert [r.seed for r in rows] == list(range(300, 340)) + [-1, -2, -3, -4, -5]
    assert meta["checksum"] == sf.read_meta(path)["checksum"]
    assert np.array_equal(built.raw, sp.raw)
    # resume on the cluster: an interrupted build continues where it was
    out2 = tmp_path / "r.ctn"
    with Executor(scheduler=external.address, connect_timeout=5) as ex:
        DesignSpace.build(DIMS, n=12, seed=300, path=out2, progress=False, executor=ex, chunk=2)
        grown = DesignSpace.build(DIMS, n=40, seed=300, path=out2, progress=False, executor=ex, chunk=2)
    assert sf.read_meta(out2)["checksum"] == meta["checksum"] and grown.seeds.tolist() == sp.seeds.tolist()


def test_space_command_on_a_cluster(external, tmp_path, capsys):
    out = tmp_path / "cli.ctn"
    assert main(["space", "120x80x50", "-n", "12", "--seed", "300", "-o", str(out), "--scheduler", external.address,
                 "--no-progress"]) == 0
    assert "12 samples" in capsys.readouterr().out and si.index_path(out).is_file()
    assert main(["space", "120x80x50", "-n", "12", "-o", str(out), "--processes", "2", "--scheduler",
                 external.address]) == 2
    assert "not allowed with argument" in capsys.readouterr().err
    assert main(["space", "120x80x50", "-n", "12", "-o", str(out), "--scheduler", "127.0.0.1:1"]) == 2
    assert "expected tcp://HOST:PORT" in capsys.readouterr().err


def test_killing_a_local_pool_worker_loses_nothing(local, tmp_path):
    sp, path = local
    out = tmp_path / "p.ctn"
    partial = tmp_path / "p.ctn.partial"
    killed: list[int] = []
    me = psutil.Process()

    def watch() -> None:
        # progress from the partial file's size, not by reading it with sqlite: the pool
        # forks its workers while this thread runs, and a child forked while another
        # thread holds sqlite's mutex deadlocks on it
        deadline = time.monotonic() + 120
        first = None
        while time.monotonic() < deadline and not killed:
            size = partial.stat().st_size if partial.exists() else 0
            first = size if first is None and size else first
            kids = [c for c in me.children() if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
            if first is not None and size >= first + 8192 and kids:
                killed.append(kids[0].pid)
                os.kill(kids[0].pid, signal.SIGKILL)
            time.sleep(0.02)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    DesignSpace.build(DIMS, n=40, seed=300, workers=2, path=out, progress=False, chunk=2)
    t.join(timeout=5)
    assert killed
    assert sf.read_meta(out)["checksum"] == sf.read_meta(path)["checksum"]
