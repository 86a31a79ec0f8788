"""The design space (paper, section 3.3): sampled offline, queried online.

Offline, :meth:`DesignSpace.build` draws ``n`` samples, ``synthesize(dims,
seed + i)`` for ``i < n``, in a process pool on every core or on a Dask
cluster (chunks of seeds; workers send back plain data only: the design's
JSON text and floats; see :mod:`cartonist.space.build`), and evaluates the
chosen metrics (:mod:`cartonist.checks.metrics`, any registered name) on
each. Then, in seed order, a sample is **accepted** (paper: "embedded") when
either

* its distance to every accepted sample, in the metric space normalized to
  [0, 1] over all successful samples, exceeds ``metric_threshold``; or
* no accepted sample has the same **topology** with **similar geometry**.

The *topology* of a design (:func:`topology_key`) is everything but its
continuous parameters: the trunk's creases (hence its net), each mechanism's
type, face and edge, and whether each tuck-and-tongue has a tongue (it adds a
panel). Two designs of one topology have *similar geometry* when the RMS
difference of their parameters, each scaled by its range at its site
(:func:`geometry_vector`), is at most ``geometry_threshold``. So a sample is
dropped only when it duplicates an accepted design in shape *and* in
properties. Acceptance is a deterministic function of the samples: an
interrupted build continues (every finished chunk is committed to
``<file>.partial``) and ends with the same space as an uninterrupted one.
:func:`accept_samples` states the rule; a build decides it with
:func:`cartonist.scale.acceptance.accept_grouped`, which takes the same
decisions for a million samples in compact arrays.

Online, :meth:`DesignSpace.query` finds the designs nearest a target: the
metrics are normalized to [0, 1] over the space (1 is the best end of each
metric, see :attr:`cartonist.checks.metrics.Metric.higher_is_better`), the
targeted columns (scaled by the square roots of their weights) go into a
``scipy.spatial.cKDTree``, and the nearest designs come back with their raw
and normalized properties. A target no design reaches still gets the
closest. ``refine=True`` goes beyond the paper: see
:mod:`cartonist.space.refine`.

Every design of a space is in one board (:attr:`DesignSpace.board`, given
to :meth:`DesignSpace.build` and recorded in the file; a file written before
boards is the paper's caliper 0), and each records its assembly class
(:func:`cartonist.checks.assembly.assembly_class`: ``line``, ``crash_lock`` or
``hand``), so ``query(..., assembly="line")`` is a filter on an array, not a
recomputation (a version 1 file has no classes and refuses the filter).

Every space also holds the **standard styles** (:data:`cartonist.styles.STYLES`:
RTE, STE, ...) made for its box in its board: they are evaluated on the
space's metrics at build time, stored in the file, and are designs of the
space after the accepted samples, marked with their names
(:attr:`DesignSpace.standards`, :meth:`DesignSpace.standard`). They count in
the normalization and a query may return one; they never take part in
accepting samples. A file written before standards were stored (version 2)
has none.

A space read from a file (:meth:`DesignSpace.load`) holds compact arrays
only: the seeds, the metrics (raw and normalized), a topology number and an
assembly code per design, taken from the index cached next to the file (``<file>.index.npz``,
written by the build or the first load); each design's JSON (and topology) is
read from the file when it is asked for, and the last few thousand parsed
designs are kept. A million designs load in about a second and take about a
hundred megabytes with their KD-tree (``benchmarks/space_query_scale.py``).

Local workers are forked where the platform can (Linux), so they inherit the
metric registry and warm caches (one sample runs in the parent first); Dask
workers and spawned ones import custom metrics by module path (see
:func:`cartonist.checks.metrics.register_metric`). The file format is
described in :mod:`cartonist.space.file`.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np

from cartonist.checks.metrics import DEFAULT_METRICS
from cartonist.design.design import Design
from cartonist.errors import CartonistError
from cartonist.model.board import Board
from cartonist.model.box import Dims
from cartonist.model.frozen import frozen
from cartonist.space import file as sf
from cartonist.space import index as si
from cartonist.space.accept import (
    GEOMETRY_THRESHOLD,
    METRIC_THRESHOLD,
    accept_samples,
    geometry_vector,
    normalize,
    topology_key,
)
from cartonist.space.build import DEFAULT_SAMPLES, MAX_SAMPLES, evaluate_seed
from cartonist.space.match import Match
from cartonist.space.store import DesignStore

if TYPE_CHECKING:
    from cartonist.scale.executor import Executor

#: parsed designs a space keeps (the oldest is dropped first)
MAX_CACHED_DESIGNS = 4096


@dataclass(frozen=True)
class MetricInfo:
    """A metric as a space records it."""

    name: str
    higher_is_better: bool
    description: str


# -- the space -----------------------------------------------------------------
class DesignSpace:
    """A sampled design space for one box: designs, their metrics, and queries.

    Build one with :meth:`build` or read one with :meth:`load`. Rows are the
    accepted designs in seed order, then the standard styles that fit the box
    (:attr:`standards`; their seeds are negative); ``raw`` and ``normalized``
    are read-only ``(N, M)`` arrays whose columns follow :attr:`metric_names`.
    """

    def __init__(self, meta: dict[str, Any], rows: Sequence[sf.Row] | None = None, *,
                 index: si.SpaceIndex | None = None, store: DesignStore | None = None) -> None:
        self._meta = dict(meta)
        n_metrics = len(meta["metrics"])
        if rows is not None:  # in memory: every row kept, designs by seed
            if index is not None or store is not None:
                raise TypeError("give rows, or index and store, not both")
            self._rows = list(rows)
            index = si.index_of_rows(self._rows, n_metrics)
            self._texts: dict[int, str] | None = {r.seed: r.design or "" for r in self._rows if r.accepted}
            self._topos: dict[int, str] = {r.seed: r.topology or "" for r in self._rows if r.accepted}
        elif index is None or store is None:
            raise TypeError("a DesignSpace needs rows, or an index and a store")
        else:  # a file: compact arrays here, each design read from the file when it is asked for
            self._texts = None
        self._index = index
        self._store = store
        #: the standard styles among the designs, in order: they are the last rows
        self.standards: tuple[str, ...] = tuple(index.standards)
        if len(index.seeds) <= len(self.standards):
            raise CartonistError("a design space needs at least one accepted design")
        self.dims = Dims(**meta["dims"])
        self.metrics = tuple(MetricInfo(m["name"], m["higher_is_better"], m["description"]) for m in meta["metrics"])
        self.metric_names = tuple(m.name for m in self.metrics)
        for name in self.metric_names:
            if not isinstance(name, str) or not name.isidentifier() or name != name.lower() or name.endswith("_norm"):
                raise CartonistError(f"bad metric name {name!r} in space")
        self.ease_weights = dict(meta["ease_weights"])
        self.board = sf.board_of(meta)
        #: the opening mechanism types the samples were drawn among (None: those registered for synthesis)
        self.openings: tuple[str, ...] | None = None if meta.get("openings") is None else tuple(meta["openings"])
        self.seeds = frozen(np.asarray(index.seeds, dtype=np.int64))
        self.topologies: Sequence[str] = _Lazy(self, self._topology, tuple, "topologies")  # read from the file
        self.raw = frozen(np.asarray(index.raw, dtype=np.float64).reshape(len(self.seeds), n_metrics))
        self._higher = np.array([m.higher_is_better for m in self.metrics])
        self.lo = frozen(self.raw.min(axis=0))
        self.hi = frozen(self.raw.max(axis=0))
        self.normalized = frozen(normalize(self.raw, self.lo, self.hi, self._higher))
        self._assembly = frozen(np.asarray(index.assembly_codes(), dtype=np.int8))
        self._col = {n: j for j, n in enumerate(self.metric_names)}
        self._designs: dict[int, Design] = {}
        self._patterns: dict[int, Any] = {}
        self._trees: dict[tuple, tuple] = {}  # query plans: names and weights -> columns, KD-tree

    # -- basic facts -------------------------------------------------------
    def __len__(self) -> int:
        return len(self.seeds)

    def standard(self, i: int) -> str | None:
        """The standard style row ``i`` is (``"rte"``, ...), or None for a sampled design."""
        i = self._at(i)
        first = self.n_accepted
        return self.standards[i - first] if i >= first else None

    @property
    def standard_rows(self) -> dict[str, int]:
        """The row of every standard style of the space, by name."""
        return {name: self.n_accepted + k for k, name in enumerate(self.standards)}

    @property
    def n_samples(self) -> int:
        """Samples drawn (accepted, rejected and failed)."""
        return self._index.n_samples

    @property
    def n_accepted(self) -> int:
        """Samples accepted: the designs of the space but its standard styles."""
        return len(self) - len(self.standards)

    @property
    def n_failed(self) -> int:
        return self._index.n_failed

    @property
    def n_rejected(self) -> int:
        return self._index.n_rejected

    @property
    def seed(self) -> int:
        return self._meta["seed"]

    @property
    def meta(self) -> dict[str, Any]:
        return json.loads(json.dumps(self._meta))

    @property
    def ranges(self) -> dict[str, tuple[float, float]]:
        """Raw ``(min, max)`` of each metric over the space."""
        return {n: (float(self.lo[j]), float(self.hi[j])) for j, n in enumerate(self.metric_names)}

    def design_json(self, i: int) -> str:
        """Row ``i``'s design.json content (compact)."""
        return self._text(self._at(i))

    def _text(self, i: int) -> str:
        seed = int(self.seeds[i])
        if self._texts is not None:
            return self._texts[seed]
        assert self._store is not None
        return self._store.text(seed)

    def _topology(self, i: int) -> str:
        seed = int(self.seeds[i])
        if self._texts is not None:
            return self._topos[seed]
        assert self._store is not None
        return self._store.topology(seed)

    def design_jsons(self) -> Iterator[tuple[int, int, str]]:
        """``(row, seed, design JSON)`` of every design in order, streamed from the file (not kept)."""
        if self._store is None:
            for i in range(len(self)):
                yield i, int(self.seeds[i]), self._text(i)
            return
        seeds = self.seeds
        for i, (seed, text) in enumerate(self._store.accepted()):
            if i >= len(seeds) or seed != seeds[i]:
                raise sf.SpaceFileError(f"{self._store.path}: damaged space file (its designs do not match its index)")
            yield i, seed, text

    def design(self, i: int) -> Design:
        """Row ``i``'s design (parsed and validated on first use).

        Raises:
            ValueError: if the stored design is not a valid design for this box.
        """
        i = self._at(i)
        d = self._designs.get(i)
        if d is None:
            try:
                d = Design.from_json(self._text(i))
                if d.board != self.board:  # a file of before boards: its designs are in its board (caliper 0)
                    d = d.with_board(self.board)
            except ValueError as e:
                raise CartonistError(f"design {i} of the space: {e}") from None
            if d.dims != self.dims:
                raise CartonistError(f"design {i} of the space is for a {d.dims} box, not {self.dims}")
            if len(self._designs) >= MAX_CACHED_DESIGNS:
                self._designs.pop(next(iter(self._designs)))
            self._designs[i] = d
        return d

    def design_in(self, i: int, board: Board) -> Design:
        """Row ``i``'s design made in ``board``: a standard style is made again for it (its
        sizes follow the caliper), a sampled design keeps its parameters (checked in that
        board, so this may raise :class:`~cartonist.design.design.DesignError`)."""
        d = self.design(i)
        if d.board == board:
            return d
        style = self.standard(i)
        if style is not None:
            from cartonist.styles import make_style

            return make_style(style, self.dims, board)
        return d.with_board(board)

    @property
    def designs(self) -> Sequence[Design]:
        """Every design, as a lazy read-only sequence."""
        return _Lazy(self, self.design, list, "designs")

    def pattern(self, i: int):
        """Row ``i``'s pattern (built on first use; the last 64 are kept)."""
        i = self._at(i)
        p = self._patterns.get(i)
        if p is None:
            from cartonist.layout.build import build_pattern

            p = build_pattern(self.design(i))
            if len(self._patterns) >= 64:
                self._patterns.pop(next(iter(self._patterns)))
            self._patterns[i] = p
        return p

    def _at(self, i) -> int:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not -len(self) <= i < len(self):
            raise CartonistError(f"design index must be an integer in [0, {len(self)}), got {i!r}")
        return int(i) % len(self)

    @property
    def has_assembly(self) -> bool:
        """Whether the file records each design's assembly class (version 1 files do not)."""
        return self._meta.get("version", sf.VERSION) >= 2

    def assembly(self, i: int) -> str | None:
        """Row ``i``'s assembly class (``line``, ``crash_lock`` or ``hand``); None when the file has none."""
        code = int(self._assembly[self._at(i)])
        return sf.ASSEMBLY_KINDS[code] if code >= 0 else None

    @property
    def assembly_codes(self) -> np.ndarray:
        """Every design's assembly class as its index in :data:`cartonist.space.file.ASSEMBLY_KINDS`
        (read-only int8; -1 not recorded)."""
        return self._assembly

    def summary(self) -> str:
        kinds = ""
        if self.has_assembly:
            counts = np.bincount(self._assembly[self._assembly >= 0], minlength=len(sf.ASSEMBLY_KINDS))
            kinds = "; assembly " + ", ".join(f"{k} {int(c)}" for k, c in zip(sf.ASSEMBLY_KINDS, counts))
        lines = [f"design space for a {self.dims} mm box in {self.board.describe()} board: {len(self)} designs "
                 f"({self.n_samples} samples, {self.n_rejected} rejected as duplicates, {self.n_failed} failed), "
                 f"{len(np.unique(self._index.topology_codes))} topologies{kinds}"]
        if self.standards:
            lines.append(f"  standard styles among them: {', '.join(self.standards)}")
        for j, m in enumerate(self.metrics):
            lines.append(f"  {m.name:<12} {self.lo[j]:>14.6g} .. {self.hi[j]:<14.6g} "
                         f"({'higher' if m.higher_is_better else 'lower'} is better)")
        return "\n".join(lines)

    # -- queries -------------------------------------------------------------
    def parse_target(self, target: Mapping[str, float], weights: Mapping[str, float] | None = None):
        """Validate a query: the targeted columns, target vector and weights.

        Raises:
            ValueError: unknown metric names, values outside [0, 1] or not finite,
                weights negative, for untargeted metrics, or all zero.
        """
        plan = self._plan(target, weights)
        return plan[0], np.array(self._values(target)), plan[3]

    def _rows_of(self, assembly: str | None) -> np.ndarray | None:
        """The rows of the designs of one assembly class (None: every row), checked."""
        if assembly is None:
            return None
        if assembly not in sf.ASSEMBLY_KINDS:
            raise CartonistError(f"assembly must be one of {', '.join(sf.ASSEMBLY_KINDS)}, got {assembly!r}")
        if not self.has_assembly:
            raise CartonistError("this space was built before assembly classes were recorded (space file version "
                                 "1); build it again (cartonist space ... --overwrite) to filter by assembly")
        rows = np.flatnonzero(self._assembly == sf.ASSEMBLY_KINDS.index(assembly))
        if not len(rows):
            counts = np.bincount(self._assembly[self._assembly >= 0], minlength=len(sf.ASSEMBLY_KINDS))
            have = ", ".join(f"{k} {int(c)}" for k, c in zip(sf.ASSEMBLY_KINDS, counts) if c)
            raise CartonistError(f"no design of this space is assembled {assembly!r} (it has {have})")
        return rows

    def _plan(self, target, weights, assembly: str | None = None) -> tuple:
        """``(cols, tree, sqrt weights, weights, names, rows)`` for a target's names,
        the weights and the assembly class (validated once, then cached); ``rows``
        maps the tree's points to the space's rows (None: the same)."""
        if (type(target) is not dict and not isinstance(target, Mapping)) or (
                weights is not None and type(weights) is not dict and not isinstance(weights, Mapping)):
            raise CartonistError("target and weights must be mappings of metric name to number")
        try:
            key = (tuple(target), None if weights is None else tuple(weights.items()), assembly)
            plan = self._trees.get(key)
        except TypeError:  # unhashable weights
            key, plan = None, None
        if plan is not None:
            return plan
        if not target:
            raise CartonistError(f"target must be a non-empty mapping of metric name to a value in [0, 1]; "
                             f"metrics: {', '.join(self.metric_names)}")
        for name in target:
            if name not in self._col:
                raise CartonistError(f"unknown metric {name!r}; this space has {', '.join(self.metric_names)}")
        names = tuple(target)
        cols = tuple(self._col[n] for n in names)
        wv = np.ones(len(cols))
        if weights is not None:
            for name, v in weights.items():
                if name not in target:
                    raise CartonistError(f"weight given for {name!r}, which has no target")
                if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                        or not math.isfinite(v) or v < 0:
                    raise CartonistError(f"weight for {name} must be a finite number >= 0, got {v!r}")
                wv[names.index(name)] = float(v)
            if not (wv > 0).any():
                raise CartonistError("at least one weight must be positive")
        from scipy.spatial import cKDTree

        rows = self._rows_of(assembly)
        sw = np.sqrt(wv)
        points = self.normalized[:, list(cols)] if rows is None else self.normalized[rows][:, list(cols)]
        plan = (cols, cKDTree(points * sw), sw, wv, names, rows)
        if key is not None:
            if len(self._trees) >= 64:
                self._trees.pop(next(iter(self._trees)))
            self._trees[key] = plan
        return plan

    @staticmethod
    def _values(target) -> list[float]:
        out = []
        for name, v in target.items():
            if type(v) is not float:
                if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                    raise CartonistError(f"target {name} must be a finite number in [0, 1], got {v!r}")
                v = float(v)
            if not 0.0 <= v <= 1.0:  # NaN fails too
                raise CartonistError(f"target {name} must be a finite number in [0, 1], got {v!r}")
            out.append(v)
        return out

    def query(self, target: Mapping[str, float], weights: Mapping[str, float] | None = None, k: int = 1,
              refine: bool = False, *, assembly: str | None = None, **refine_options) -> list[Match]:
        """The ``k`` designs nearest ``target`` (normalized values in [0, 1]).

        Only the metrics named in ``target`` count; ``weights`` (1 by default)
        scale their squared differences. ``assembly`` (``line``, ``crash_lock``
        or ``hand``) keeps only the designs of that assembly class (recorded
        per design in the file: a filter, not a recomputation; a refined
        design of another class is dropped). With ``refine=True``, when the nearest
        design is farther than ``refine_options["threshold"]`` (see
        :func:`cartonist.space.refine.refine`), the parameters of the few nearest
        designs' topologies are optimized and a closer valid design, if found,
        comes first.

        Raises:
            ValueError: on a bad target, weights, k or assembly class, or no
                design of that class.
        """
        cols, tree, sw, wv, names, rows = self._plan(target, weights, assembly)
        tv = self._values(target)
        size = len(self) if rows is None else len(rows)
        if type(k) is not int or not 1 <= k <= size:
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= size:
                raise CartonistError(f"k must be an integer in [1, {size}], got {k!r}")
        d, idx = tree.query(np.array(tv) * sw, int(k))
        tgt = dict(zip(names, tv))
        pairs = [(float(d), int(idx))] if k == 1 else [(float(dd), int(i)) for dd, i in zip(d, idx)]
        out = [self._match(int(i) if rows is None else int(rows[i]), dd, tgt) for dd, i in pairs]
        if refine:
            from cartonist.space.refine import refine as _refine

            better = _refine(self, tgt, dict(zip(names, wv.tolist())), out[0].distance, **refine_options)
            if better is not None and assembly is not None:
                from cartonist.checks.assembly import assembly_class

                if assembly_class(better.pattern).kind != assembly:
                    better = None
            if better is not None:
                out = [better] + out[: k - 1]
        return out

    def _match(self, i: int, distance: float, target: dict) -> Match:
        names = self.metric_names
        return Match(self, i, distance, dict(zip(names, self.raw[i].tolist())),
                     dict(zip(names, self.normalized[i].tolist())), target)

    def normalize_raw(self, raw: Mapping[str, float]) -> dict[str, float]:
        """Normalize raw metric values with this space's ranges (may leave [0, 1])."""
        vec = np.array([raw[n] for n in self.metric_names], float)
        span = self.hi - self.lo
        x = np.where(span > 0, (vec - self.lo) / np.where(span > 0, span, 1.0), 0.5)
        x = np.where(self._higher | (span <= 0), x, 1.0 - x)
        return dict(zip(self.metric_names, x.tolist()))

    # -- files -----------------------------------------------------------------
    def save(self, path) -> None:
        """Write the space (every sample, accepted or not) to ``path`` atomically."""
        p = Path(path)
        if p.exists() and not p.is_file():
            raise CartonistError(f"{p} exists and is not a file")
        if not p.parent.is_dir():
            raise CartonistError(f"folder {p.parent} does not exist")
        try:
            if self._store is not None:  # read from a file: copy it as it is (it was checked on load)
                self._store.copy_to(p)
            else:
                sf.write(p, {k: v for k, v in self._meta.items() if k not in ("checksum", "complete")}, self._rows)
        except (OSError, sqlite3.Error) as e:
            raise CartonistError(f"cannot write {p}: {e}") from None

    @classmethod
    def load(cls, path, *, cache: bool = True) -> "DesignSpace":
        """Read a ``.ctn`` file: its compact index, with each design read from the file when asked for.

        The first load checks the whole file (SQLite's check, every sample,
        the checksum) and caches what queries need next to it,
        ``<path>.index.npz`` (plain NumPy arrays, no pickles; see
        :mod:`cartonist.space.file`); later loads of the unchanged file read
        that cache instead. ``cache=False`` neither reads nor writes it.

        Raises:
            ValueError: when the file is missing, unreadable, damaged, truncated,
                of another version, or not a space file.
        """
        meta = sf.read_meta(path)
        index = si.load_index(path, meta) if cache else None
        if index is None:
            meta, index = si.scan(path)
            if cache:
                si.save_index(path, meta, index)
        store = DesignStore(path, meta)
        try:
            return cls(meta, index=index, store=store)
        except (KeyError, TypeError, ValueError) as e:
            store.close()
            raise sf.SpaceFileError(f"{path}: damaged space file ({e})") from None

    # -- building --------------------------------------------------------------
    @classmethod
    def build(cls, dims, n: int = DEFAULT_SAMPLES, seed: int = 0, workers: int | None = None, path=None,
              progress: bool = True, *, metrics: Sequence[str] = DEFAULT_METRICS,
              ease_weights: Mapping[str, float] | None = None, metric_threshold: float = METRIC_THRESHOLD,
              geometry_threshold: float = GEOMETRY_THRESHOLD, chunk: int | None = None,
              overwrite: bool = False, executor: Executor | None = None, board: Board | str | None = None,
              caliper: float | None = None, openings: Sequence[str] | None = None) -> "DesignSpace":
        """Sample ``n`` designs (seeds ``seed .. seed + n - 1``) and keep the accepted ones.

        With ``path``, the build is resumable: finished chunks are committed to
        ``<path>.partial``, which is renamed to ``path`` when the build is
        complete. Running again with the same box, seed, metrics, weights and
        board continues an interrupted build, or extends a finished one to a
        larger ``n``; a smaller ``n``, other options and files of an older
        version (1) are refused unless ``overwrite``.

        Every sample is synthesized in ``board`` (a
        :class:`~cartonist.model.board.Board` or preset name; default a common
        folding boxboard), with ``caliper`` (mm) overriding its thickness (see
        :func:`cartonist.model.board.as_board`); the file records it, and the
        designs load in it. ``openings`` (opening mechanism types, e.g.
        ``("tuck_and_tongue", "crash_lock_bottom")``) are those synthesis draws
        among (default: those registered for synthesis; see
        :func:`cartonist.make.synthesis.synthesize`); the file records them.

        The chunks of seeds run on ``executor`` (a
        :class:`cartonist.scale.executor.Executor`: a local pool, a local Dask
        cluster or an existing one; it is not closed here), or by default on
        a local pool of ``workers`` processes (one per core; 1 runs them in
        this process). Results come back to this process, which alone writes
        the file. ``workers`` and ``executor`` are exclusive.

        Raises:
            ValueError: on bad arguments, a file built with other options, or
                when no sample succeeds.
            KeyboardInterrupt: on Ctrl-C or SIGTERM; finished chunks are kept.
        """
        from cartonist.space.build import build_space

        return build_space(cls, dims, n, seed, workers, path, progress, metrics=metrics, ease_weights=ease_weights,
                           metric_threshold=metric_threshold, geometry_threshold=geometry_threshold, chunk=chunk,
                           overwrite=overwrite, executor=executor, board=board, caliper=caliper, openings=openings)


class _Lazy(Sequence):
    """A read-only view of one thing per design of a space, each got when asked for:
    ``get(row)`` gives it, ``whole`` makes a slice's container (tuple or list)."""

    def __init__(self, space: DesignSpace, get, whole, what: str) -> None:
        self._space, self._get, self._whole, self._what = space, get, whole, what

    def __len__(self) -> int:
        return len(self._space)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return self._whole(self._get(j) for j in range(*i.indices(len(self))))
        return self._get(self._space._at(i))

    def __iter__(self) -> Iterator:
        for i in range(len(self)):
            yield self._get(i)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, str):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"<{len(self)} {self._what}>"


__all__ = ["DesignSpace", "Match", "MetricInfo", "accept_samples", "evaluate_seed", "geometry_vector", "normalize",
           "topology_key", "DEFAULT_SAMPLES", "METRIC_THRESHOLD", "GEOMETRY_THRESHOLD", "MAX_SAMPLES"]
