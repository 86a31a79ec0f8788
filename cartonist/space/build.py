"""Building a design space: sampling chunks of seeds on an executor, committing
finished chunks to the ``.ctn`` working file, and deciding acceptance.

:func:`build_space` is :meth:`cartonist.space.DesignSpace.build`. The chunks
run on a :class:`cartonist.scale.executor.Executor`: by default a local pool
of forked worker processes (they inherit the metric registry and warm caches;
one sample runs in the parent first), or a Dask cluster, whose workers import
the metrics by module path. Each task, :func:`evaluate_chunk`, gets plain data
(the box, its seeds, the board, the metric names, weights and import paths)
and sends back plain data (the design's JSON text, its assembly class and
floats). This process alone
writes the file, one transaction per finished chunk, so a build that is
stopped, killed or loses a worker keeps every chunk that came back and
continues where it was; a chunk that ran twice (a worker died after
finishing it) is the same rows written again.

Memory on this process does not grow with the designs: the seeds still to
do are one compact array, at most a few chunks are in flight, and
acceptance (:func:`_finalize`) streams the samples once from the file into
compact arrays (the normalized metrics, the geometry vectors per topology)
for :func:`cartonist.scale.acceptance.accept_grouped`, then streams them once
more for the checksum.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import signal
import sqlite3
import threading
from array import array
from collections.abc import Iterator, Mapping, Sequence
from contextlib import ExitStack, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cartonist.checks.metrics import DEFAULT_METRICS, check_weights, get_metric, is_registered, register_metric
from cartonist.errors import CartonistError
from cartonist.exchange.atomic import exclusive_lock
from cartonist.model.board import Board, as_board
from cartonist.model.box import Dims
from cartonist.space import file as sf
from cartonist.space import index as si
from cartonist.space.accept import (
    GEOMETRY_THRESHOLD,
    METRIC_THRESHOLD,
    geometry_vector,
    normalize,
    topology_key,
)
from cartonist.version import __version__

if TYPE_CHECKING:
    from cartonist.scale.executor import Executor

DEFAULT_SAMPLES = 10_000
MAX_SAMPLES = 10_000_000
#: seeds per task at most when ``chunk`` is not given
MAX_CHUNK = 50

#: a chunk of seeds as a task: (dims, seeds or style names, metric names, ease weights, metric specs,
#: board as a dict, opening types or None)
SeedChunk = tuple[tuple[float, float, float], list[int | str], tuple[str, ...], dict[str, float],
                  tuple[tuple[str, str | None, bool, bool], ...], dict[str, Any], tuple[str, ...] | None]


# -- what the workers run ----------------------------------------------------------
def evaluate_seed(dims: Dims, seed: int, names: Sequence[str], weights: Mapping[str, float],
                  board: Board | None = None, openings: Sequence[str] | None = None) -> tuple:
    """One sample as plain data: ``(seed, design JSON, topology, metrics JSON, error, 0, assembly class)``
    (the fields of :class:`cartonist.space.file.Row`), synthesized in ``board`` (default: the default board)
    with openings drawn among ``openings`` (default: those registered for synthesis)."""
    from cartonist.checks.assembly import assembly_class
    from cartonist.make.synthesis import SynthesisError, synthesize

    try:
        pattern = synthesize(dims, seed=seed, board=board, openings=openings)
    except SynthesisError as e:
        return (seed, None, None, None, f"synthesis: {e}", 0, None)
    try:
        vals = [get_metric(n)(pattern, weights) for n in names]
    except Exception as e:  # a user's metric may raise anything: record it for this sample
        return (seed, None, None, None, f"metric: {type(e).__name__}: {e}", 0, None)
    kind = assembly_class(pattern).kind
    d = pattern.design.to_dict()
    return (seed, json.dumps(d, separators=(",", ":")), topology_key(d), json.dumps(vals), None, 0, kind)


def evaluate_style(dims: Dims, style: str, names: Sequence[str], weights: Mapping[str, float],
                   board: Board | None = None) -> tuple:
    """A standard style made for the box as plain data, like :func:`evaluate_seed`, with the
    style's name in place of the seed (an error where the style does not fit the box)."""
    from cartonist.checks.assembly import assembly_class
    from cartonist.styles import style_pattern

    try:
        pattern = style_pattern(style, dims, board)
    except CartonistError as e:
        return (style, None, None, None, f"style: {e}", 0, None)
    try:
        vals = [get_metric(n)(pattern, weights) for n in names]
    except Exception as e:  # as for a sample
        return (style, None, None, None, f"metric: {type(e).__name__}: {e}", 0, None)
    d = pattern.design.to_dict()
    return (style, json.dumps(d, separators=(",", ":")), topology_key(d), json.dumps(vals), None, 1,
            assembly_class(pattern).kind)


def as_row(result: tuple) -> sf.Row:
    """A worker's result as a stored row: a standard style's (its name in place of the seed) or a sample's."""
    if isinstance(result[0], str):
        from cartonist.styles import STYLES

        name, design, topology, metrics, error, accepted, kind = result
        return sf.Row(sf.standard_seed(list(STYLES).index(name)), design, topology, metrics, error, accepted, kind, name)
    return sf.Row(*result)


def evaluate_chunk(task: SeedChunk) -> list[tuple]:
    """The samples of one chunk of seeds (a task; runs in a worker process or here).
    A name in place of a seed is a standard style (:func:`evaluate_style`).

    Metrics the worker does not know yet (a Dask worker is not forked from
    this process) are registered from their import paths first.
    """
    dims, seeds, names, weights, specs, board, openings = task
    for name, path, higher, uses in specs:
        if path is not None and (not is_registered(name) or get_metric(name).path != path):
            register_metric(name, path, higher_is_better=higher, uses_weights=uses, replace=True)
    box = Dims(*dims)
    the_board = Board.from_dict(board)
    return [evaluate_style(box, s, names, weights, the_board) if isinstance(s, str)
            else evaluate_seed(box, s, names, weights, the_board, openings) for s in seeds]


class _Interrupted(KeyboardInterrupt):
    """SIGTERM during a build, handled like Ctrl-C."""


def _on_sigterm(signum, frame):
    raise _Interrupted()


# -- the build -----------------------------------------------------------------------
def build_space(cls, dims, n: int = DEFAULT_SAMPLES, seed: int = 0, workers: int | None = None, path=None,
                progress: bool = True, *, metrics: Sequence[str] = DEFAULT_METRICS,
                ease_weights: Mapping[str, float] | None = None, metric_threshold: float = METRIC_THRESHOLD,
                geometry_threshold: float = GEOMETRY_THRESHOLD, chunk: int | None = None, overwrite: bool = False,
                executor: Executor | None = None, board: Board | str | None = None, caliper: float | None = None,
                openings: Sequence[str] | None = None):
    """:meth:`cartonist.space.DesignSpace.build` (``cls`` is the class to return)."""
    if executor is not None and workers is not None:
        raise CartonistError("give workers or an executor, not both: the executor has its own workers")
    cfg = _config(dims, n, seed, executor.workers if executor is not None else workers, metrics, ease_weights,
                  metric_threshold, geometry_threshold, chunk, as_board(board, caliper=caliper), openings)
    meta = cfg["meta"]
    with ExitStack() as guard:
        partial = None
        if path is None:
            conn = sqlite3.connect(":memory:")
            sf.create(conn, {**meta, "complete": False, "checksum": None})
        else:
            path = Path(path)
            if path.exists() and not path.is_file():
                raise CartonistError(f"{path} exists and is not a file")
            if not path.parent.is_dir():
                raise CartonistError(f"folder {path.parent} does not exist")
            if not os.access(path.parent, os.W_OK | os.X_OK):
                raise CartonistError(f"cannot write in folder {path.parent}")
            guard.enter_context(exclusive_lock(path))  # one writer per file
            partial = path.with_name(path.name + ".partial")
            if overwrite:
                partial.unlink(missing_ok=True)
            if partial.exists():
                old = sf.read_meta(partial, allow_incomplete=True, check=True)
                _same_config(old, meta, partial, "an unfinished build")
            elif path.exists() and not overwrite:
                old = sf.read_meta(path)
                _same_config(old, meta, path, "a space")
                if old["n"] > n:
                    raise CartonistError(f"{path} already holds a space of {old['n']} samples; n = {n} would drop "
                                         f"{old['n'] - n} of them: overwrite it (--overwrite, overwrite=True) to "
                                         "build a smaller one")
                if old["n"] == n and old["metric_threshold"] == metric_threshold \
                        and old["geometry_threshold"] == geometry_threshold:
                    return cls.load(path)  # already complete
                _copy(path, partial)
            conn = sf.open_partial(partial)
            if not partial.stat().st_size:
                sf.create(conn, {**meta, "complete": False, "checksum": None})
            else:
                sf.set_meta(conn, {"n": n, "complete": False, "checksum": None})
                conn.commit()
        try:
            todo = _todo(conn, seed, n)
            styles = _styles_todo(conn)
            if len(todo) or styles:
                _run(conn, cfg, todo, styles, progress, already=n - len(todo), executor=executor)
            final, index = _finalize(conn, cfg)
            rows = None if partial is not None else list(sf.stored_rows(conn))
        except _NothingValid:
            conn.close()
            if partial is not None:  # every seed was tried and failed: nothing worth resuming
                partial.unlink(missing_ok=True)
            raise
        finally:
            conn.close()
        if partial is None:
            return cls(final, rows)
        os.replace(partial, path)
        si.save_index(path, final, index)  # the first load needs no scan (a cache: failing to write it is fine)
    return cls.load(path)


def _todo(conn: sqlite3.Connection, seed: int, n: int) -> np.ndarray:
    """The seeds of ``seed .. seed + n - 1`` not in the working file yet, as one int64 array."""
    have = np.zeros(n, bool)
    cur = conn.execute("SELECT seed FROM samples WHERE seed >= ? AND seed < ?", (seed, seed + n))
    while block := cur.fetchmany(65536):
        have[np.fromiter((s for (s,) in block), np.int64, len(block)) - seed] = True
    return np.flatnonzero(~have).astype(np.int64) + seed


def _styles_todo(conn: sqlite3.Connection) -> list[str]:
    """The standard styles not in the working file yet."""
    from cartonist.styles import STYLES

    have = {s for (s,) in conn.execute("SELECT style FROM standards")}
    return [s for s in STYLES if s not in have]


# -- build helpers -------------------------------------------------------------
def _config(dims, n, seed, workers, metrics, ease_weights, metric_threshold, geometry_threshold, chunk,
            board: Board, openings: Sequence[str] | None = None) -> dict:
    if not isinstance(dims, Dims):
        try:
            dims = Dims(*dims)
        except TypeError:
            raise CartonistError("dims must be (length, width, height)") from None
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_SAMPLES:
        raise CartonistError(f"n must be an integer in [1, {MAX_SAMPLES}], got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0 or seed + n >= 2**62:
        raise CartonistError(f"seed must be a non-negative integer (seed + n below 2^62), got {seed!r}")
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= 256:
        raise CartonistError(f"workers must be an integer in [1, 256], got {workers!r}")
    if isinstance(metrics, str) or not isinstance(metrics, Sequence) or not metrics:
        raise CartonistError("metrics must be a non-empty sequence of registered metric names")
    names = tuple(metrics)
    if len(set(names)) != len(names):
        raise CartonistError(f"metrics must not repeat: {list(names)}")
    infos = [get_metric(m) for m in names]
    weights = check_weights(ease_weights)
    for k, v in (("metric_threshold", metric_threshold), ("geometry_threshold", geometry_threshold)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise CartonistError(f"{k} must be a finite number >= 0, got {v!r}")
    if openings is not None:
        from cartonist.mechanisms import opening_types

        if isinstance(openings, str) or not isinstance(openings, Sequence) or not openings \
                or not all(isinstance(t, str) and t in opening_types() for t in openings):
            raise CartonistError(f"openings must be a non-empty sequence of opening mechanism types "
                                 f"({', '.join(opening_types())}), got {openings!r}")
        openings = list(dict.fromkeys(openings))
    if chunk is None:
        chunk = max(1, min(MAX_CHUNK, n // (8 * workers) or 1))
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise CartonistError(f"chunk must be a positive integer, got {chunk!r}")
    meta = {
        "format": sf.FORMAT, "version": sf.VERSION,
        "dims": {"length": dims.length, "width": dims.width, "height": dims.height},
        "seed": int(seed), "n": int(n),
        "metrics": [{"name": m.name, "higher_is_better": m.higher_is_better, "description": m.description}
                    for m in infos],
        "ease_weights": weights, "metric_threshold": float(metric_threshold),
        "geometry_threshold": float(geometry_threshold), "created_by": f"cartonist {__version__}",
        "board": board.to_dict(), "openings": openings,
    }
    return {"meta": meta, "dims": dims, "workers": int(workers), "chunk": int(chunk), "infos": infos, "board": board}


#: what a space file of an older version lacks
_LACKS = {1: "no board, no assembly classes, no standard styles", 2: "no standard styles"}


def _same_config(old: dict, new: dict, where, what: str) -> None:
    if old.get("version") != new["version"]:
        lacks = _LACKS.get(old.get("version"), "another layout")  # type: ignore[arg-type]
        raise CartonistError(f"{where} is {what} of space file version {old.get('version')!r}, written by an older "
                             f"Cartonist ({lacks}); this one writes version {new['version']}: "
                             "overwrite it to build it again")
    diffs = [k for k in ("dims", "seed", "metrics", "ease_weights", "board", "openings") if old.get(k) != new.get(k)]
    if diffs:
        boards = ""
        if "board" in diffs:
            boards = f" (built in {sf.board_of(old).describe()}, asked for {sf.board_of(new).describe()})"
        raise CartonistError(f"{where} is {what} with other {', '.join(diffs)}{boards}; use the same options to "
                             "continue it, or overwrite it")


def _copy(src: Path, dst: Path) -> None:
    import shutil

    from cartonist.exchange.atomic import atomic_path

    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)


def _progress(enabled: bool):
    if not enabled:
        return nullcontext(None)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn("sampling"), BarColumn(), MofNCompleteColumn(), TextColumn("designs"),
                    TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                    console=Console(stderr=True), transient=False)


def _metric_specs(infos, executor: Executor) -> tuple[tuple[str, str | None, bool, bool], ...]:
    """Each metric's ``(name, import path, higher is better, uses weights)``; workers that are not
    forked from this process need the path."""
    forked = executor.backend == "in-process" or (executor.backend == "processes"
                                                  and "fork" in mp.get_all_start_methods())
    specs = []
    for m in infos:
        if not forked and m.path is None:
            raise CartonistError(f"metric {m.name!r} cannot be imported by worker processes; register it as "
                                 f"'module:function' (or define it at module level), or build on local processes")
        specs.append((m.name, m.path, m.higher_is_better, m.uses_weights))
    return tuple(specs)


def _run(conn, cfg: dict, todo: np.ndarray, styles: list[str], progress: bool, already: int,
         executor: Executor | None) -> None:
    """Evaluate the seeds in ``todo`` and the standard ``styles``, committing each finished chunk as it comes back."""
    from cartonist.scale.executor import Executor

    meta = cfg["meta"]
    dims, names, weights = cfg["dims"], tuple(m["name"] for m in meta["metrics"]), dict(meta["ease_weights"])
    opens = None if meta["openings"] is None else tuple(meta["openings"])
    size = cfg["chunk"]
    local = executor is None or executor.backend in ("in-process", "processes")
    if local:
        # the first sample runs here: it imports and warms every cache (nets, OCC)
        # once, before local workers fork and inherit them (a cluster's workers
        # import their own, and this process then never loads the geometry kernel)
        if len(todo):
            sf.add_rows(conn, [sf.Row(*evaluate_seed(dims, int(todo[0]), names, weights, cfg["board"], opens))])
            already += 1
            todo = todo[1:]
        if not len(todo):
            sf.add_rows(conn, [as_row(evaluate_style(dims, s, names, weights, cfg["board"])) for s in styles])
            return
    n_chunks = -(-len(todo) // size) + len(styles)
    ex = executor if executor is not None else Executor(workers=max(1, min(cfg["workers"], n_chunks)))
    specs = _metric_specs(cfg["infos"], ex)
    box = dims.as_tuple()
    board = cfg["board"].to_dict()

    def tasks() -> Iterator[SeedChunk]:
        for style in styles:  # one task each, first: a few designs and their metrics
            yield (box, [style], names, weights, specs, board, opens)
        for a in range(0, len(todo), size):
            yield (box, todo[a:a + size].tolist(), names, weights, specs, board, opens)

    main = threading.current_thread() is threading.main_thread()
    old_term = signal.signal(signal.SIGTERM, _on_sigterm) if main else None
    results = None
    try:
        ex.start()  # local workers fork now, before the progress bar starts its thread
        with _progress(progress) as bar:
            job = bar.add_task("sampling", total=meta["n"], completed=already) if bar is not None else None
            results = ex.map_unordered(evaluate_chunk, tasks(), key=lambda t: t[1][0])
            for _, rows in results:
                stored = [as_row(r) for r in rows]
                sf.add_rows(conn, stored)
                if bar is not None and job is not None:
                    bar.advance(job, sum(r.style is None for r in stored))
    finally:
        if results is not None:
            results.close()  # cancels what is still running (an interruption, a lost cluster)
        if executor is None:
            ex.close()
        if main:
            signal.signal(signal.SIGTERM, old_term)


class _NothingValid(CartonistError):
    """Every sample of a build failed."""


def _finalize(conn, cfg: dict) -> tuple[dict[str, Any], si.SpaceIndex]:
    """Decide acceptance over every sample, mark the working file complete; its meta and index.

    One streamed pass collects, per successful sample, its seed, metrics, a
    topology number (topologies are told apart by a 128-bit digest of their
    key) and its geometry vector, all into flat arrays: no Python object per
    sample or per topology but the digest. The decisions are
    :func:`cartonist.scale.acceptance.accept_grouped`'s, over the topologies
    with two samples or more, sliced from those arrays one at a time; a
    second streamed pass computes the checksum inside the same transaction.
    """
    from cartonist.scale.acceptance import accept_grouped

    meta = cfg["meta"]
    lo, n, m = meta["seed"], meta["n"], len(meta["metrics"])
    seeds, raw, codes, geo, lengths, kinds = array("q"), array("d"), array("q"), array("d"), array("H"), array("b")
    topologies: dict[bytes, int] = {}
    count = failed = 0
    first_error = None
    for seed, design, topo, metrics, error, kind in conn.execute(
            "SELECT seed, design, topology, metrics, error, assembly FROM samples WHERE seed >= ? AND seed < ? "
            "ORDER BY seed", (lo, lo + n)):
        row = sf.Row(seed, design, topo, metrics, error, 0, kind)
        bad = sf.check_row(row, m)
        if bad:
            raise sf.SpaceFileError(f"the working file of this build is damaged (sample {seed!r}: {bad}); "
                                    "overwrite it to start again")
        count += 1
        if error is not None:
            failed += 1
            first_error = first_error or error
            continue
        key = hashlib.blake2b(topo.encode("utf-8"), digest_size=16).digest()
        codes.append(topologies.setdefault(key, len(topologies)))
        g = geometry_vector(json.loads(design))
        geo.extend(g.tolist())
        lengths.append(len(g))
        seeds.append(seed)
        raw.extend(json.loads(metrics))
        kinds.append(sf.assembly_code(kind))
    k = len(seeds)
    if not k:
        raise _NothingValid(f"no sample succeeded for a {cfg['dims']} mm box (first error: {first_error or 'no samples'})")
    values = np.frombuffer(raw, np.float64).reshape(k, m)
    higher = np.array([x["higher_is_better"] for x in meta["metrics"]])
    pts = normalize(values, values.min(axis=0), values.max(axis=0), higher)
    code_of = np.frombuffer(codes, np.int64)
    keep = accept_grouped(pts, _groups(code_of, np.frombuffer(lengths, np.uint16), np.frombuffer(geo, np.float64)),
                          meta["metric_threshold"], meta["geometry_threshold"])
    del pts, geo
    all_seeds = np.frombuffer(seeds, np.int64)
    standards = _standards(conn, m, topologies)
    del topologies
    with conn:
        conn.execute("DELETE FROM samples WHERE seed < ? OR seed >= ?", (lo, lo + n))
        conn.execute("UPDATE samples SET accepted = 0 WHERE accepted != 0")
        conn.executemany("UPDATE samples SET accepted = 1 WHERE seed = ?", ((int(s),) for s in all_seeds[keep]))
        digest = sf.checksum(sf.stored_rows(conn))
        final = {**meta, "complete": True, "checksum": digest}
        sf.set_meta(conn, final)
    std_seeds, std_raw, std_codes, std_kinds, std_names = standards
    index = si.SpaceIndex(np.concatenate([all_seeds[keep], std_seeds]), np.vstack([values[keep], std_raw]),
                          np.concatenate([code_of[keep], std_codes]).astype(np.int32), count, failed,
                          k - int(keep.sum()), np.concatenate([np.frombuffer(kinds, np.int8)[keep], std_kinds]),
                          std_names)
    return final, index


def _standards(conn, m: int, topologies: dict[bytes, int]) -> tuple:
    """The standard styles of the working file that fit the box, checked, as index arrays
    ``(seeds, raw, topology codes, assembly codes, names)``; a style's topology number is
    its topology's among the samples (``topologies``, digest to number), or a new one."""
    seeds, raw, codes, kinds, names = [], [], [], [], []
    for row in sf.standard_rows(conn):
        bad = sf.check_row(row, m)
        if bad:
            raise sf.SpaceFileError(f"the working file of this build is damaged (standard {row.style!r}: {bad}); "
                                    "overwrite it to start again")
        if not row.ok:
            continue
        seeds.append(row.seed)
        raw.append(json.loads(row.metrics or ""))
        key = hashlib.blake2b((row.topology or "").encode("utf-8"), digest_size=16).digest()
        codes.append(topologies.setdefault(key, len(topologies)))
        kinds.append(sf.assembly_code(row.assembly))
        names.append(row.style or "")
    return (np.array(seeds, np.int64), np.array(raw, np.float64).reshape(len(seeds), m), np.array(codes, np.int64),
            np.array(kinds, np.int8), tuple(names))


def _groups(codes: np.ndarray, lengths: np.ndarray, flat: np.ndarray) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """``(sample indices, geometry rows)`` of each topology (and vector length) with two samples or more.

    ``flat`` holds every sample's geometry vector one after the other,
    ``lengths`` their lengths; a group's rows are gathered when it is reached.
    """
    starts = np.concatenate([[0], np.cumsum(lengths, dtype=np.int64)[:-1]])
    order = np.lexsort((lengths, codes))  # stable: ascending sample index within a group
    key = codes[order] * 65536 + lengths[order]
    bounds = np.flatnonzero(np.diff(key)) + 1
    for a, b in zip(np.concatenate([[0], bounds]).tolist(), np.concatenate([bounds, [len(order)]]).tolist()):
        if b - a < 2:
            continue
        idx = order[a:b]
        d = int(lengths[idx[0]])
        rows = flat[starts[idx][:, None] + np.arange(d)] if d else np.empty((len(idx), 0))
        yield idx.astype(np.int64), rows
