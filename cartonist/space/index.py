"""The compact index of a space file, and its cache next to the file.

What queries need of a large space (the accepted seeds, their metrics, a
number per topology, the assembly codes, the sample counts, the standard
styles) is a :class:`SpaceIndex` of NumPy arrays. :func:`scan` checks a whole
file while streaming its rows (SQLite's ``quick_check``, every row, the
checksum) and returns it; :func:`save_index` caches it next to the file as
``<file>.index.npz``, a NumPy archive of plain arrays (read with
``allow_pickle=False``) keyed by the file's checksum, size, modification time
and inode, and :func:`load_index` returns it only while that key matches the
file (anything else, a damaged archive included, is a cache miss). The file
itself is :mod:`cartonist.space.file`.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import zipfile
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from cartonist.space.file import (
    ASSEMBLY_KINDS,
    MAX_FILE_BYTES,
    UNKNOWN_ASSEMBLY,
    Row,
    assembly_code,
    check_complete,
    checked_meta,
    checked_rows,
    fail,
    open_file,
    row_line,
)

__all__ = ["SpaceIndex", "index_of_rows", "scan", "index_path", "save_index", "load_index"]

INDEX_SUFFIX = ".index.npz"
INDEX_VERSION = 3


@dataclass(frozen=True)
class SpaceIndex:
    """What queries need of a space, as compact arrays: no Python object per sample.

    ``seeds`` (int64), ``raw`` (float64, one row of metric values per
    design, columns in meta order), ``topology_codes`` (int32, one number
    per distinct topology; the topologies themselves stay in the file) and
    ``assembly`` (int8, the index in :data:`ASSEMBLY_KINDS` of each design's
    assembly class, -1 when not recorded) are the *accepted* samples in seed
    order, then the standard styles that fit the box (``standards`` names
    them, in order; their seeds are negative, see :func:`standard_seed`);
    ``n_samples``, ``n_failed`` and ``n_rejected`` count every sample.
    """

    seeds: np.ndarray
    raw: np.ndarray
    topology_codes: np.ndarray
    n_samples: int
    n_failed: int
    n_rejected: int
    assembly: np.ndarray | None = None  # None: every one unknown (-1)
    standards: tuple[str, ...] = ()

    def assembly_codes(self) -> np.ndarray:
        """``assembly`` as an int8 array, -1 everywhere when it is None."""
        if self.assembly is None:
            return np.full(len(self.seeds), UNKNOWN_ASSEMBLY, np.int8)
        return self.assembly


class IndexBuilder:
    """Collects the accepted rows of a space into a :class:`SpaceIndex`."""

    def __init__(self, n_metrics: int) -> None:
        self.m = n_metrics
        self.seeds = array("q")
        self.raw = array("d")
        self.codes = array("q")
        self.kinds = array("b")
        self.names: dict[str, int] = {}
        self.styles: list[str] = []
        self.n = self.failed = self.rejected = 0

    def add(self, row: Row) -> None:
        if row.style is not None:  # a standard: a design of the space when it fits, never a sample
            if row.ok:
                self._keep(row)
                self.styles.append(row.style)
            return
        self.n += 1
        if not row.ok:
            self.failed += 1
            return
        if not row.accepted:
            self.rejected += 1
            return
        self._keep(row)

    def _keep(self, row: Row) -> None:
        self.seeds.append(row.seed)
        self.raw.extend(json.loads(row.metrics or ""))
        self.codes.append(self.names.setdefault(row.topology or "", len(self.names)))
        self.kinds.append(assembly_code(row.assembly))

    def index(self) -> SpaceIndex:
        k = len(self.seeds)
        return SpaceIndex(np.frombuffer(self.seeds, np.int64).copy(),
                          np.frombuffer(self.raw, np.float64).reshape(k, self.m).copy(),
                          np.frombuffer(self.codes, np.int64).astype(np.int32), self.n, self.failed, self.rejected,
                          np.frombuffer(self.kinds, np.int8).copy(), tuple(self.styles))


def index_of_rows(rows: Iterable[Row], n_metrics: int) -> SpaceIndex:
    """The :class:`SpaceIndex` of rows in seed order (each already checked)."""
    b = IndexBuilder(n_metrics)
    for r in rows:
        b.add(r)
    return b.index()


def scan(path) -> tuple[dict[str, Any], SpaceIndex]:
    """Check a complete space file as :func:`read` does, keeping only its :class:`SpaceIndex`.

    The rows are streamed (checked, hashed and dropped one by one), so memory
    does not grow with the designs' text.

    Raises:
        SpaceFileError: as :func:`read`.
    """
    p, conn = open_file(path)
    try:
        meta = checked_meta(p, conn, False, check=True)
        b = IndexBuilder(len(meta["metrics"]))
        h = hashlib.sha256()
        first = last = None
        version = meta["version"]
        for r in checked_rows(p, conn, b.m, version):
            h.update(row_line(r, version))
            if r.style is None:
                first = r.seed if first is None else first
                last = r.seed
            b.add(r)
        check_complete(p, meta, h.hexdigest(), b.n, first, last, len(b.seeds) - len(b.styles))
        return meta, b.index()
    except sqlite3.Error as e:
        raise fail(p, f"damaged space file ({e})") from None
    finally:
        conn.close()


def index_path(path) -> Path:
    """Where the index of the space file ``path`` is cached: ``<path>.index.npz``."""
    p = Path(path)
    return p.with_name(p.name + INDEX_SUFFIX)


def _index_key(path: Path, meta: dict[str, Any]) -> str:
    """What the cached index belongs to: this file's checksum, size, modification time and inode."""
    st = path.stat()
    return f"{INDEX_VERSION}:{meta['checksum']}:{st.st_size}:{st.st_mtime_ns}:{st.st_ino}"


def save_index(path, meta: dict[str, Any], index: SpaceIndex) -> Path | None:
    """Cache ``index`` next to the space file ``path`` (atomically); None when that cannot be written.

    The cache is a NumPy ``.npz`` of plain arrays (no pickles): the index
    and the key of the file it belongs to (:func:`load_index` checks it).
    """
    from cartonist.exchange.atomic import atomic_path

    p = Path(path)
    target = index_path(p)
    try:
        key = _index_key(p, meta)
        with atomic_path(target) as tmp, open(tmp, "wb") as f:
            np.savez(f, key=np.array(key), seeds=index.seeds, raw=index.raw, codes=index.topology_codes,
                     assembly=index.assembly_codes(), styles=np.array(index.standards, dtype="U32"),
                     counts=np.array([index.n_samples, index.n_failed, index.n_rejected], np.int64))
    except (OSError, ValueError):
        return None
    return target


def load_index(path, meta: dict[str, Any]) -> SpaceIndex | None:
    """The cached index of the space file ``path`` if it belongs to the file as it is now, else None.

    A missing, stale (another checksum, size, time or inode), damaged or
    malformed cache is None: the caller rebuilds it with :func:`scan`.
    """
    p = Path(path)
    target = index_path(p)
    try:
        if not target.is_file() or target.stat().st_size > MAX_FILE_BYTES:
            return None
        with np.load(target, allow_pickle=False) as z:
            if set(z.files) != {"key", "seeds", "raw", "codes", "assembly", "styles", "counts"} \
                    or str(z["key"]) != _index_key(p, meta):
                return None
            seeds, raw, codes, kinds, counts = z["seeds"], z["raw"], z["codes"], z["assembly"], z["counts"]
            styles = z["styles"]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    m = len(meta["metrics"])
    k = len(seeds)
    n_std = len(styles) if styles.ndim == 1 and styles.dtype.kind == "U" else -1
    ns = k - n_std  # the accepted samples come first
    ok = (0 <= n_std and seeds.dtype == np.int64 and seeds.ndim == 1 and raw.dtype == np.float64 and raw.shape == (k, m)
          and codes.dtype == np.int32 and codes.shape == (k,) and counts.dtype == np.int64 and counts.shape == (3,)
          and kinds.dtype == np.int8 and kinds.shape == (k,)
          and bool(((kinds >= UNKNOWN_ASSEMBLY) & (kinds < len(ASSEMBLY_KINDS))).all())
          and ns >= 1 and bool(np.isfinite(raw).all())
          and bool((np.diff(seeds[:ns]) > 0).all()) and int(seeds[0]) >= 0 and bool((seeds[ns:] < 0).all())
          and len(set(seeds[ns:].tolist())) == n_std and int(codes.min()) >= 0
          and int(counts[0]) == meta["n"] and ns + int(counts[1]) + int(counts[2]) == int(counts[0]))
    if not ok:
        return None
    return SpaceIndex(seeds, raw, codes, int(counts[0]), int(counts[1]), int(counts[2]), kinds,
                      tuple(str(x) for x in styles.tolist()))
