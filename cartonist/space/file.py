"""The design-space file (``.ctn``): SQLite, versioned, no pickles.

A ``.ctn`` file is an SQLite 3 database with ``PRAGMA application_id`` =
0x43544E31 ("CTN1") and ``PRAGMA user_version`` = 3, and three tables::

    meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)     -- every value is JSON
    samples(seed INTEGER PRIMARY KEY,                   -- synthesize(dims, seed)
            design TEXT,       -- design.json content (compact JSON), NULL if it failed
            topology TEXT,     -- topology key (see cartonist.space.space.topology_key)
            metrics TEXT,      -- JSON array of raw metric values, in meta "metrics" order
            error TEXT,        -- why synthesis or a metric failed, else NULL
            accepted INTEGER NOT NULL,   -- 1: in the space, 0: rejected or failed
            assembly TEXT)     -- the assembly class (line, crash_lock, hand), NULL if it failed
    standards(style TEXT PRIMARY KEY,                   -- a standard style, made for the box
              position INTEGER NOT NULL UNIQUE,         -- its place in the list (0, 1, ...)
              design, topology, metrics, error, assembly)   -- as in samples

``meta`` keys: ``format`` ("cartonist-space"), ``version`` (2), ``dims``
({"length", "width", "height"} in mm), ``seed`` (first seed) and ``n`` (the
samples are seeds ``seed .. seed + n - 1``), ``metrics`` (a list of
``{"name", "higher_is_better", "description"}``), ``ease_weights`` (folding-
ease weight per step kind), ``metric_threshold`` and ``geometry_threshold``
(acceptance), ``complete`` (true once every sample is in and acceptance is
decided), ``checksum`` (SHA-256 over every sample row, see :func:`checksum`),
``created_by``, ``board`` (the board every sample was synthesized in:
``{"name", "caliper", "grain"}``, see :class:`cartonist.model.board.Board`)
and ``openings`` (the opening mechanism types synthesis drew among, or null
for those registered for synthesis; see :func:`cartonist.make.synthesis.synthesize`).

**Standard styles.** Every space holds the standard styles
(:data:`cartonist.styles.STYLES`) made for its box in its board, evaluated
on its metrics, so its non-standard designs can be told from them and
measured against them: ``standards`` has one row per style (an ``error``
where the style does not fit the box). They are never dropped as
duplicates and take no part in deciding which samples are accepted; every
one that fits is a design of the space, after the accepted samples, and
marked with its name. As a :class:`Row` a standard has the seed ``-1 -
position`` and its ``style``; the checksum covers its row after the
samples' rows.

**Version 2** files (written before standards were stored) are read as
they are: they have no standards. A build continues or extends only a file of
this version (3).

**Version 1** files (written before boards and assembly classes) are read
too: they have no ``board`` (their designs are the paper's zero-thickness
model, caliper 0) and no ``assembly`` column (the class of their designs is
unknown: ``cartonist table`` leaves it empty and ``pick --assembly``
refuses them with a one-line reason; rebuild them to have it). A build never
continues or extends a version 1 file: it is refused unless overwritten.

Every evaluated sample is kept, accepted or not, so an interrupted build can
continue and a finished one can be extended to more samples exactly as if it
had been built in one go. A build writes ``<file>.partial``, committing one
transaction per finished chunk of samples, and renames it over ``<file>``
when complete; :func:`write` writes a temporary file next to the target and
renames it. A reader never sees a half-written ``.ctn``.

**The index.** What queries need of a large space is a compact
:class:`cartonist.space.index.SpaceIndex` of NumPy arrays, made by checking
the whole file once and cached next to it (:mod:`cartonist.space.index`);
:class:`~cartonist.space.store.DesignStore` reads single designs from the
file when they are asked for.
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

from cartonist.errors import CartonistError

FORMAT = "cartonist-space"
VERSION = 3
#: the file versions this Cartonist reads
READS = (1, 2, 3)
APPLICATION_ID = 0x43544E31  # "CTN1"
SQLITE_MAGIC = b"SQLite format 3\x00"
MAX_FILE_BYTES = 32 << 30  # a 10-million-sample space is about 14 GB

SCHEMA = """
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE samples(
    seed INTEGER PRIMARY KEY,
    design TEXT,
    topology TEXT,
    metrics TEXT,
    error TEXT,
    accepted INTEGER NOT NULL DEFAULT 0,
    assembly TEXT
);
CREATE TABLE standards(
    style TEXT PRIMARY KEY,
    position INTEGER NOT NULL UNIQUE,
    design TEXT,
    topology TEXT,
    metrics TEXT,
    error TEXT,
    assembly TEXT
);
"""
#: the assembly classes a sample may record (:data:`cartonist.checks.assembly.KINDS`), and their
#: codes in the index (-1: not recorded, a version 1 file)
ASSEMBLY_KINDS = ("line", "crash_lock", "hand")
UNKNOWN_ASSEMBLY = -1

META_KEYS = ("format", "version", "dims", "seed", "n", "metrics", "ease_weights", "metric_threshold",
             "geometry_threshold", "complete", "checksum", "created_by")
#: meta keys of version 2 files on top of :data:`META_KEYS`
META_KEYS_2 = ("board",)
#: meta keys of version 3 files on top of those: the opening mechanisms synthesis drew among
#: (a list of type names, or null for those registered for synthesis)
META_KEYS_3 = ("openings",)


@dataclass(frozen=True)
class Row:
    """One evaluated sample, as stored."""

    seed: int
    design: str | None
    topology: str | None
    metrics: str | None  # JSON array text, kept verbatim (it is what the checksum covers)
    error: str | None
    accepted: int = 0
    assembly: str | None = None  # the assembly class; None when failed (or a version 1 file)
    style: str | None = None  # a standard style's name (its seed is -1 - its position); None for a sample

    @property
    def ok(self) -> bool:
        return self.error is None


def standard_seed(position: int) -> int:
    """The seed that stands for the standard style at ``position`` (-1, -2, ...)."""
    return -1 - int(position)


def row_line(r: Row, version: int = VERSION) -> bytes:
    """The line of one row that the checksum covers (version 1 rows have no assembly; a
    standard's line ends with its style's name)."""
    fields: list[Any] = [r.seed, r.design, r.topology, r.metrics, r.error, r.accepted]
    if version >= 2:
        fields.append(r.assembly)
    if r.style is not None:
        fields.append(r.style)
    return json.dumps(fields).encode("utf-8") + b"\n"


def checksum(rows: Iterable[Row], version: int = VERSION) -> str:
    """SHA-256 over the rows in seed order, one JSON line per row (:func:`row_line`)."""
    h = hashlib.sha256()
    for r in rows:
        h.update(row_line(r, version))
    return h.hexdigest()


def board_of(meta: dict[str, Any]):
    """The board of a space's meta: its ``board``, or caliper 0 for a version 1 file."""
    from cartonist.model.board import ZERO_BOARD, Board

    return Board.from_dict(meta["board"]) if "board" in meta else ZERO_BOARD


def assembly_code(kind: str | None) -> int:
    """A sample's assembly class as its index code (-1 when not recorded)."""
    return ASSEMBLY_KINDS.index(kind) if kind in ASSEMBLY_KINDS else UNKNOWN_ASSEMBLY


class SpaceFileError(CartonistError):
    """A space file that cannot be read, is not a space file, or is damaged."""


# -- writing -------------------------------------------------------------------
def create(conn: sqlite3.Connection, meta: dict[str, Any]) -> None:
    """Initialise an empty database as a space file."""
    conn.executescript(SCHEMA)
    conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    conn.execute(f"PRAGMA user_version = {VERSION}")
    set_meta(conn, meta)
    conn.commit()


def set_meta(conn: sqlite3.Connection, meta: dict[str, Any]) -> None:
    conn.executemany("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)",
                     [(k, json.dumps(v, allow_nan=False)) for k, v in meta.items()])


def add_rows(conn: sqlite3.Connection, rows: Sequence[Row]) -> None:
    """Insert (or replace) rows in one transaction: samples, and standards (rows with a ``style``)."""
    with conn:
        conn.executemany("INSERT OR REPLACE INTO samples(seed, design, topology, metrics, error, accepted, assembly) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?)",
                         [(r.seed, r.design, r.topology, r.metrics, r.error, r.accepted, r.assembly)
                          for r in rows if r.style is None])
        conn.executemany("INSERT OR REPLACE INTO standards(style, position, design, topology, metrics, error, assembly) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?)",
                         [(r.style, -1 - r.seed, r.design, r.topology, r.metrics, r.error, r.assembly)
                          for r in rows if r.style is not None])


def stored_rows(conn: sqlite3.Connection, version: int = VERSION) -> Iterator[Row]:
    """Every row as stored, unchecked: the samples in seed order, then the standards in their order."""
    assembly = "assembly" if version >= 2 else "NULL"
    yield from (Row(*r) for r in conn.execute(
        f"SELECT seed, design, topology, metrics, error, accepted, {assembly} FROM samples ORDER BY seed"))
    if version >= 3:
        yield from standard_rows(conn)


def standard_rows(conn: sqlite3.Connection) -> Iterator[Row]:
    """The standard styles' rows as stored (a version 3 file), unchecked, in their order."""
    for pos, style, design, topo, metrics, error, kind in conn.execute(
            "SELECT position, style, design, topology, metrics, error, assembly FROM standards ORDER BY position"):
        seed = standard_seed(pos) if isinstance(pos, int) and not isinstance(pos, bool) and pos >= 0 else pos
        yield Row(seed, design, topo, metrics, error, int(error is None), kind, style)


def write(path, meta: dict[str, Any], rows: Sequence[Row]) -> None:
    """Write a complete space file atomically (temporary file, then rename)."""
    from cartonist.exchange.atomic import atomic_path

    target = Path(path)
    with atomic_path(target) as tmp:
        conn = sqlite3.connect(str(tmp))
        try:
            create(conn, {**meta, "checksum": checksum(rows), "complete": True})
            add_rows(conn, rows)
        finally:
            conn.close()


def open_partial(path: Path) -> sqlite3.Connection:
    """Open (creating if needed) a build's working file."""
    conn = sqlite3.connect(str(path))
    conn.execute("PRAGMA synchronous = NORMAL")
    return conn


# -- reading -------------------------------------------------------------------
def fail(path, why: str) -> SpaceFileError:
    return SpaceFileError(f"{path}: {why}")


def open_file(path) -> tuple[Path, sqlite3.Connection]:
    """The checked path of a space file and a read-only connection to it (header checked)."""
    from cartonist.exchange.inputs import InputFileError, check_regular_file

    p = Path(path)
    try:
        check_regular_file(p, MAX_FILE_BYTES, "space")
        with open(p, "rb") as f:  # a regular file: the open cannot block
            head = f.read(100)
    except InputFileError as e:
        raise SpaceFileError(f"{e}; not a space file" if "larger than" in str(e) else str(e)) from None
    except OSError as e:
        raise fail(p, f"cannot read: {e.strerror or e}") from None
    if len(head) < 100 or not head.startswith(SQLITE_MAGIC):
        raise fail(p, "not a Cartonist space file (not an SQLite database, or truncated)")
    try:
        conn = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True, check_same_thread=False)
    except sqlite3.Error as e:
        raise fail(p, f"cannot open: {e}") from None
    return p, conn


def read(path, *, allow_incomplete: bool = False) -> tuple[dict[str, Any], list[Row]]:
    """Read and check a space file: its meta (validated) and every row.

    For large spaces, :func:`scan` checks the same without keeping the rows.

    Raises:
        SpaceFileError: (a ValueError) with a one-line reason when the file is
            missing, unreadable, not a space file, truncated, corrupted or of
            another version.
    """
    p, conn = open_file(path)
    try:
        meta = checked_meta(p, conn, allow_incomplete, check=True)
        rows = list(checked_rows(p, conn, len(meta["metrics"]), meta["version"]))
        if meta["complete"]:
            samples = [r for r in rows if r.style is None]
            check_complete(p, meta, checksum(rows, meta["version"]), len(samples),
                            samples[0].seed if samples else None, samples[-1].seed if samples else None,
                            sum(r.accepted for r in samples))
        return meta, rows
    except sqlite3.Error as e:
        raise fail(p, f"damaged space file ({e})") from None
    finally:
        conn.close()


def read_meta(path, *, allow_incomplete: bool = False, check: bool = False) -> dict[str, Any]:
    """The validated meta of a space file, without reading its samples.

    With ``check``, SQLite's ``quick_check`` runs over the whole file too.

    Raises:
        SpaceFileError: as :func:`read`, for what the header and meta show.
    """
    p, conn = open_file(path)
    try:
        return checked_meta(p, conn, allow_incomplete, check)
    except sqlite3.Error as e:
        raise fail(p, f"damaged space file ({e})") from None
    finally:
        conn.close()


def checked_meta(p: Path, conn: sqlite3.Connection, allow_incomplete: bool, check: bool) -> dict[str, Any]:
    app = conn.execute("PRAGMA application_id").fetchone()[0]
    if app != APPLICATION_ID:
        raise fail(p, "not a Cartonist space file (wrong application id)")
    if check:
        result = conn.execute("PRAGMA quick_check").fetchall()
        if result != [("ok",)]:
            raise fail(p, f"damaged space file ({result[0][0]})")
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if not {"meta", "samples"} <= tables:
        raise fail(p, "not a Cartonist space file (tables missing)")
    meta: dict[str, Any] = {}
    for key, value in conn.execute("SELECT key, value FROM meta"):
        try:
            meta[key] = json.loads(value)
        except (TypeError, ValueError, RecursionError):
            raise fail(p, f"damaged space file (meta {key!r} is not JSON)") from None
    if meta.get("format") != FORMAT:
        raise fail(p, f"not a Cartonist space file (format must be {FORMAT!r})")
    if isinstance(meta.get("version"), bool) or meta.get("version") not in READS:
        raise fail(p, f"unsupported space file version {meta.get('version')!r}; this Cartonist reads versions "
                       f"{', '.join(map(str, READS))}")
    if meta["version"] >= 3 and "standards" not in tables:
        raise fail(p, "damaged space file (its standards table is missing)")
    problems = check_meta(meta)
    if problems:
        raise fail(p, "damaged space file (" + "; ".join(problems) + ")")
    if not meta["complete"] and not allow_incomplete:
        raise fail(p, "an unfinished build; run `cartonist space` with the same options again to finish it")
    return meta


def checked_rows(p: Path, conn: sqlite3.Connection, n_metrics: int, version: int = VERSION) -> Iterator[Row]:
    """Every stored row (:func:`stored_rows`), each checked (:func:`check_row`)."""
    for row in stored_rows(conn, version):
        bad = check_row(row, n_metrics)
        if bad:
            what = f"sample {row.seed!r}" if row.style is None else f"standard {row.style!r}"
            raise fail(p, f"damaged space file ({what}: {bad})")
        yield row


def check_complete(p: Path, meta: dict[str, Any], digest: str, count: int, first: int | None, last: int | None,
                    accepted: int) -> None:
    if meta["checksum"] != digest:
        raise fail(p, "damaged space file (checksum mismatch: the samples were changed or cut short)")
    lo, n = meta["seed"], meta["n"]
    if count != n or (count and (first != lo or last != lo + n - 1)):
        raise fail(p, f"damaged space file (expected the {n} samples of seeds {lo}..{lo + n - 1}, found {count})")
    if not accepted:
        raise fail(p, "damaged space file (no accepted sample)")


def _finite(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def check_meta(meta: dict[str, Any]) -> list[str]:
    """What is wrong with a space file's meta (empty when it is fine)."""
    out = []
    version = meta.get("version")
    keys = META_KEYS + (META_KEYS_2 if version != 1 else ()) + (META_KEYS_3 if version not in (1, 2) else ())
    missing = [k for k in keys if k not in meta]
    if missing:
        return [f"meta keys missing: {missing}"]
    extra = sorted(set(meta) - set(keys))
    if extra:
        out.append(f"unknown meta keys {extra}")
    if "board" in meta:
        try:
            board_of(meta)
        except ValueError as e:
            out.append(f"board: {e}")
    opens = meta.get("openings")
    if opens is not None and (not isinstance(opens, list) or not opens or not all(isinstance(t, str) for t in opens)):
        out.append("openings must be null or a non-empty list of mechanism type names")
    dims = meta["dims"]
    if (not isinstance(dims, dict) or set(dims) != {"length", "width", "height"}
            or not all(_finite(v) and v > 0 for v in dims.values())):
        out.append("dims must be positive length, width and height")
    for k in ("seed", "n"):
        v = meta[k]
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if k == "n" else 0) or v >= 2**62:
            out.append(f"{k} must be a non-negative integer")
    ms = meta["metrics"]
    if (not isinstance(ms, list) or not ms
            or any(not isinstance(m, dict) or set(m) != {"name", "higher_is_better", "description"}
                   or not isinstance(m["name"], str) or not isinstance(m["higher_is_better"], bool)
                   or not isinstance(m["description"], str) for m in ms)):
        out.append("metrics must be a non-empty list of {name, higher_is_better, description}")
    elif len({m["name"] for m in ms}) != len(ms):
        out.append("metric names must be unique")
    w = meta["ease_weights"]
    if not isinstance(w, dict) or not all(isinstance(k, str) and _finite(v) and v >= 0 for k, v in w.items()):
        out.append("ease_weights must map step kinds to weights >= 0")
    for k in ("metric_threshold", "geometry_threshold"):
        if not _finite(meta[k]) or meta[k] < 0:
            out.append(f"{k} must be a finite number >= 0")
    if not isinstance(meta["complete"], bool):
        out.append("complete must be true or false")
    if meta["complete"] and not isinstance(meta["checksum"], str):
        out.append("checksum missing")
    return out


def check_row(row: Row, n_metrics: int) -> str:
    """What is wrong with one stored row ('' when it is fine)."""
    if isinstance(row.seed, bool) or not isinstance(row.seed, int):
        return "seed is not an integer" if row.style is None else "position is not an integer >= 0"
    if row.style is not None:
        from cartonist.styles import STYLES

        if row.seed >= 0:
            return "position is not an integer >= 0"
        if row.style not in STYLES:
            return f"unknown style {row.style!r}"
    elif row.seed < 0:
        return "seed is negative"
    if row.accepted not in (0, 1):
        return "accepted must be 0 or 1"
    if row.assembly is not None and row.assembly not in ASSEMBLY_KINDS:
        return f"assembly must be one of {', '.join(ASSEMBLY_KINDS)}"
    if row.error is not None:
        if not isinstance(row.error, str) or row.accepted or row.assembly is not None:
            return "a failed sample must have a text error, no assembly class, and not be accepted"
        return ""
    if not isinstance(row.design, str) or not isinstance(row.topology, str) or not isinstance(row.metrics, str):
        return "design, topology and metrics must be text"
    try:
        vals = json.loads(row.metrics)
    except (ValueError, RecursionError):
        return "metrics are not JSON"
    if not isinstance(vals, list) or len(vals) != n_metrics or not all(_finite(v) for v in vals):
        return f"metrics must be a list of {n_metrics} finite numbers"
    return ""
