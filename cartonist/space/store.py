"""The design texts of a space file, read when asked (:class:`DesignStore`)."""

from __future__ import annotations

import json
import sqlite3
import threading
import weakref
from pathlib import Path
from typing import Any, Iterator

from cartonist.space.file import fail, open_file

__all__ = ["DesignStore"]


class DesignStore:
    """The design texts of a space file, read from it when asked (one read-only connection, kept open).

    The connection is to the file as it was opened: a build that replaces the
    file later does not change what this store reads.
    """

    def __init__(self, path, meta: dict[str, Any]) -> None:
        p, conn = open_file(path)
        try:
            row = conn.execute("SELECT value FROM meta WHERE key = 'checksum'").fetchone()
        except sqlite3.Error as e:
            conn.close()
            raise fail(p, f"damaged space file ({e})") from None
        if row is None or json.loads(row[0]) != meta["checksum"]:
            conn.close()
            raise fail(p, "the file changed while it was being opened; open it again")
        self.path = p
        self._version = int(meta["version"])
        self._conn = conn
        self._lock = threading.Lock()
        self._closer = weakref.finalize(self, conn.close)  # closed with the space, not left to the collector

    def text(self, seed: int) -> str:
        """The design JSON of sample ``seed`` (a negative seed: a standard style's, see
        :func:`cartonist.space.file.standard_seed`)."""
        return self._field("design", seed)

    def topology(self, seed: int) -> str:
        """The topology key of sample ``seed``."""
        return self._field("topology", seed)

    def _field(self, column: str, seed: int) -> str:
        seed = int(seed)
        sql = (f"SELECT {column} FROM samples WHERE seed = ?" if seed >= 0 else
               f"SELECT {column} FROM standards WHERE position = ?")
        with self._lock:
            try:
                row = self._conn.execute(sql, (seed if seed >= 0 else -1 - seed,)).fetchone()
            except sqlite3.Error as e:
                raise fail(self.path, f"damaged space file ({e})") from None
        if row is None or not isinstance(row[0], str):
            what = f"sample {seed}" if seed >= 0 else f"standard style {-1 - seed}"
            raise fail(self.path, f"damaged space file ({what} has no {column})")
        return row[0]

    def accepted(self, block: int = 4096) -> Iterator[tuple[int, str]]:
        """``(seed, design JSON)`` of every accepted sample in seed order, read ``block`` rows at a
        time, then of every standard style that fits the box (negative seeds, in their order)."""
        yield from self._samples(block)
        if self._version < 3:
            return
        with self._lock:
            try:
                rows = self._conn.execute("SELECT position, design FROM standards WHERE error IS NULL "
                                          "ORDER BY position").fetchall()
            except sqlite3.Error as e:
                raise fail(self.path, f"damaged space file ({e})") from None
        yield from ((-1 - pos, text) for pos, text in rows)

    def _samples(self, block: int) -> Iterator[tuple[int, str]]:
        last = -1
        while True:
            with self._lock:
                try:
                    rows = self._conn.execute("SELECT seed, design FROM samples WHERE accepted = 1 AND seed > ? "
                                              "ORDER BY seed LIMIT ?", (last, block)).fetchall()
                except sqlite3.Error as e:
                    raise fail(self.path, f"damaged space file ({e})") from None
            if not rows:
                return
            yield from rows
            last = rows[-1][0]

    def copy_to(self, target: Path) -> None:
        """Write the whole file (an exact copy) to ``target`` atomically."""
        from cartonist.exchange.atomic import atomic_path

        with atomic_path(target) as tmp:
            dst = sqlite3.connect(str(tmp))
            try:
                with self._lock:
                    self._conn.backup(dst)
            finally:
                dst.close()

    def close(self) -> None:
        with self._lock:
            self._closer()
