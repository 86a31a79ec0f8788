"""The design-space scatter: linked 2D projections of the normalized metrics.

Each projection is drawn in two layers with one coordinate system (an SVG
``viewBox`` of :data:`SIZE` x :data:`SIZE` units):

* :meth:`Scatter.base_svg`: axes, ticks, titles and the sample cloud as an
  embedded PNG (rasterized here with numpy, so ten thousand points cost one
  small image instead of ten thousand DOM nodes), and the standard styles
  for the space's box (``standards``: RTE, STE, ...) as named diamonds, so the
  non-standard designs that beat them show. Sent once per space.
* :meth:`Scatter.marks_svg`: the target (red crosshair) and the current
  design (black ring), a few hundred bytes, redrawn on every change.

:meth:`Scatter.pick` maps a click (as a fraction of the plot's width and
height) to the nearest sample in that projection, or to a new target when the
click is on empty paper.

A space of more than :data:`MAX_DRAWN` designs (a million, say) is drawn from
a fixed random subset of that many (:func:`drawn_rows`): at 600 x 600 pixels
the cloud looks the same, and drawing stays a fraction of a second. Picks and
queries still use every design.
"""

from __future__ import annotations

import base64
import struct
import zlib
from xml.sax.saxutils import escape

import numpy as np

SIZE = 300.0
LEFT, RIGHT, TOP, BOTTOM = 40.0, 10.0, 10.0, 38.0  # plot area margins in viewBox units
RASTER = 2  # PNG pixels per viewBox unit
PICK_RADIUS = 0.035  # normalized units: a click this close to a sample selects it
MAX_DRAWN = 50_000  # samples drawn at most; a larger space is drawn from a fixed random subset (picks use all)

_VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], float)


def colormap(v: np.ndarray) -> np.ndarray:
    """Viridis-like RGB (uint8) for values in [0, 1]."""
    v = np.clip(np.asarray(v, float), 0, 1) * (len(_VIRIDIS) - 1)
    i = np.minimum(v.astype(int), len(_VIRIDIS) - 2)
    f = (v - i)[..., None]
    return (_VIRIDIS[i] * (1 - f) + _VIRIDIS[i + 1] * f).astype(np.uint8)


def png_bytes(rgba: np.ndarray) -> bytes:
    """Encode an (h, w, 4) uint8 array as PNG."""
    h, w, _ = rgba.shape
    raw = b"".join(b"\x00" + rgba[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def drawn_rows(n: int, limit: int = MAX_DRAWN) -> np.ndarray | None:
    """The rows drawn of ``n`` samples: None for all of them, else ``limit`` rows, sorted, the same every time.

    >>> drawn_rows(10) is None, len(drawn_rows(200_000)), drawn_rows(200_000)[:2].tolist() == drawn_rows(200_000)[:2].tolist()
    (True, 50000, True)
    """
    if n <= limit:
        return None
    return np.sort(np.random.default_rng(0).choice(n, size=limit, replace=False))


def _plot_box() -> tuple[float, float, float, float]:
    return LEFT, TOP, SIZE - RIGHT, SIZE - BOTTOM


def to_view(x, y):
    """Normalized (x, y) in [0, 1] to viewBox coordinates."""
    x0, y0, x1, y1 = _plot_box()
    return x0 + np.asarray(x) * (x1 - x0), y1 - np.asarray(y) * (y1 - y0)


def from_fraction(fx: float, fy: float) -> tuple[float, float]:
    """A click at fractions (fx, fy) of the plot element to normalized coordinates."""
    x0, y0, x1, y1 = _plot_box()
    return (fx * SIZE - x0) / (x1 - x0), (y1 - fy * SIZE) / (y1 - y0)


class Scatter:
    """Projections of an (N, M) normalized metric table.

    ``pairs`` are the (x, y) column pairs drawn; the third of the first three
    metrics colours each projection's points (for two metrics there is none).
    """

    def __init__(self, normalized: np.ndarray, names, labels=None, pairs=None, standards=()) -> None:
        self.x = np.asarray(normalized, float)
        #: ``(name, normalized vector)`` of the standard styles, marked by name (:mod:`cartonist.styles`)
        self.standards = [(str(n), np.asarray(v, float)) for n, v in standards]
        self.names = list(names)
        self.labels = list(labels or names)
        m = self.x.shape[1]
        if pairs is None:
            pairs = [(0, 1), (0, 2), (1, 2)] if m >= 3 else [(0, 1)] if m == 2 else [(0, 0)]
        self.pairs = [tuple(p) for p in pairs]
        rows = drawn_rows(len(self.x))
        self._drawn = self.x if rows is None else self.x[rows]
        self._base = [self._render(k) for k in range(len(self.pairs))]

    def colour_column(self, k: int) -> int | None:
        i, j = self.pairs[k]
        rest = [c for c in range(min(3, self.x.shape[1])) if c not in (i, j)]
        return rest[0] if rest else None

    # -- base layer -----------------------------------------------------------
    def _raster(self, k: int) -> bytes:
        i, j = self.pairs[k]
        w = int(SIZE * RASTER)
        x = self._drawn
        vx, vy = to_view(x[:, i], x[:, j])
        px, py = vx * RASTER, vy * RASTER
        c = self.colour_column(k)
        rgb = colormap(x[:, c]) if c is not None else np.tile(np.array([[60, 100, 170]], np.uint8), (len(px), 1))
        n = len(px)
        alpha = 0.85 if n < 500 else 0.6 if n < 3000 else 0.45
        r = 3.2 if n < 500 else 2.4 if n < 3000 else 1.8
        rr = int(np.ceil(r))
        offs = [(dx, dy, max(0.0, min(1.0, r + 0.5 - np.hypot(dx, dy))))
                for dx in range(-rr, rr + 1) for dy in range(-rr, rr + 1)]
        offs = [(dx, dy, cov) for dx, dy, cov in offs if cov > 0]
        cx, cy = np.rint(px).astype(int), np.rint(py).astype(int)
        col = rgb.astype(float) / 255.0
        acc = np.zeros((w * w, 3))  # colour weighted by coverage
        wsum = np.zeros(w * w)
        logt = np.zeros(w * w)  # log of the transmitted light: alpha = 1 - exp(logt)
        for dx, dy, cov in offs:
            xx, yy = cx + dx, cy + dy
            ok = (xx >= 0) & (xx < w) & (yy >= 0) & (yy < w)
            flat = yy[ok] * w + xx[ok]
            a = alpha * cov
            np.add.at(acc, flat, col[ok] * a)
            np.add.at(wsum, flat, a)
            np.add.at(logt, flat, np.log1p(-a))
        out = np.zeros((w * w, 4), np.uint8)
        hit = wsum > 0
        out[hit, :3] = np.clip(acc[hit] / wsum[hit, None] * 255, 0, 255)
        out[hit, 3] = np.clip((1 - np.exp(logt[hit])) * 255, 0, 255)
        out[:, :3] &= 0xF8  # a few bits less per channel: a third of the bytes, no visible change
        out[:, 3] &= 0xF0
        return png_bytes(out.reshape(w, w, 4))

    def _render(self, k: int) -> str:
        i, j = self.pairs[k]
        x0, y0, x1, y1 = _plot_box()
        uri = "data:image/png;base64," + base64.b64encode(self._raster(k)).decode("ascii")
        s = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {SIZE:g} {SIZE:g}" width="100%" height="100%" '
             f'class="cx-scatter-base" font-family="Roboto, sans-serif">',
             f'<rect x="{x0}" y="{y0}" width="{x1 - x0}" height="{y1 - y0}" fill="#fafafa" stroke="#bdbdbd"/>']
        for t in (0.25, 0.5, 0.75):
            gx, gy = to_view(t, t)
            s.append(f'<line x1="{gx:.1f}" y1="{y0}" x2="{gx:.1f}" y2="{y1}" stroke="#eeeeee"/>')
            s.append(f'<line x1="{x0}" y1="{gy:.1f}" x2="{x1}" y2="{gy:.1f}" stroke="#eeeeee"/>')
        s.append(f'<image href="{uri}" x="0" y="0" width="{SIZE:g}" height="{SIZE:g}" '
                 f'preserveAspectRatio="none" style="image-rendering:auto"/>')
        for t in (0.0, 0.5, 1.0):
            gx, gy = to_view(t, t)
            s.append(f'<text x="{gx:.1f}" y="{y1 + 13}" font-size="10" text-anchor="middle" fill="#616161">{t:g}</text>')
            s.append(f'<text x="{x0 - 5}" y="{gy + 3.5:.1f}" font-size="10" text-anchor="end" fill="#616161">{t:g}</text>')
        for name, v in self.standards:  # a standard style: a diamond and its name (clamped to the plot)
            sx, sy = to_view(np.clip(v[i], 0, 1), np.clip(v[j], 0, 1))
            # the name goes on the side with room for it (about 6 units a letter at this size)
            right = sx + 8 + 6 * len(name) <= SIZE
            tx, anchor = (sx + 8, "start") if right else (sx - 8, "end")
            s.append(f'<g class="cx-standard"><path d="M{sx:.1f} {sy - 6:.1f}L{sx + 6:.1f} {sy:.1f}L{sx:.1f} '
                     f'{sy + 6:.1f}L{sx - 6:.1f} {sy:.1f}Z" fill="#ffffff" stroke="#6a1b9a" stroke-width="1.8"/>'
                     f'<text x="{tx:.1f}" y="{sy - 6:.1f}" font-size="10" text-anchor="{anchor}" '
                     f'fill="#6a1b9a">{escape(name)}</text></g>')
        s.append(f'<text x="{(x0 + x1) / 2}" y="{SIZE - 8}" font-size="12" text-anchor="middle" fill="#212121">'
                 f'{escape(self.labels[i])} →</text>')
        s.append(f'<text x="12" y="{(y0 + y1) / 2}" font-size="12" text-anchor="middle" fill="#212121" '
                 f'transform="rotate(-90 12 {(y0 + y1) / 2})">{escape(self.labels[j])} →</text>')
        s.append("</svg>")
        return "".join(s)

    def base_svg(self, k: int) -> str:
        return self._base[k]

    # -- marks ------------------------------------------------------------------
    def marks_svg(self, k: int, target, current) -> str:
        """Target (crosshair) and current design (ring) on projection ``k``.

        ``target`` and ``current`` are normalized vectors (``current`` may be
        None); values outside [0, 1] are drawn at the border.
        """
        i, j = self.pairs[k]
        x0, y0, x1, y1 = _plot_box()
        s = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {SIZE:g} {SIZE:g}" width="100%" height="100%" '
             f'class="cx-scatter-marks">']
        if current is not None:
            cx, cy = to_view(np.clip(current[i], 0, 1), np.clip(current[j], 0, 1))
            tx, ty = to_view(np.clip(target[i], 0, 1), np.clip(target[j], 0, 1))
            s.append(f'<line x1="{tx:.1f}" y1="{ty:.1f}" x2="{cx:.1f}" y2="{cy:.1f}" stroke="#d32f2f" '
                     f'stroke-width="1" stroke-dasharray="3,2"/>')
        tx, ty = to_view(np.clip(target[i], 0, 1), np.clip(target[j], 0, 1))
        s.append(f'<g class="cx-target" stroke="#d32f2f" stroke-width="1.6" fill="none">'
                 f'<line x1="{tx - 9:.1f}" y1="{ty:.1f}" x2="{tx + 9:.1f}" y2="{ty:.1f}"/>'
                 f'<line x1="{tx:.1f}" y1="{ty - 9:.1f}" x2="{tx:.1f}" y2="{ty + 9:.1f}"/>'
                 f'<circle cx="{tx:.1f}" cy="{ty:.1f}" r="4.5"/></g>')
        if current is not None:
            cx, cy = to_view(np.clip(current[i], 0, 1), np.clip(current[j], 0, 1))
            s.append(f'<g class="cx-current"><circle cx="{cx:.1f}" cy="{cy:.1f}" r="7" fill="none" stroke="#ffffff" '
                     f'stroke-width="4"/><circle cx="{cx:.1f}" cy="{cy:.1f}" r="7" fill="none" stroke="#111111" '
                     f'stroke-width="2"/></g>')
        s.append("</svg>")
        return "".join(s)

    # -- picking ------------------------------------------------------------------
    def pick(self, k: int, fx: float, fy: float) -> tuple[int | None, tuple[float, float]]:
        """The sample nearest a click at fractions ``(fx, fy)`` of projection ``k``.

        Returns ``(index or None, (u, v))``: the index when a sample lies within
        :data:`PICK_RADIUS`, and the clicked point in normalized units clamped to
        [0, 1] (a new target for the two metrics on the axes).
        """
        i, j = self.pairs[k]
        u, v = from_fraction(fx, fy)
        d = np.hypot(self.x[:, i] - u, self.x[:, j] - v)
        best = int(np.argmin(d)) if len(d) else None
        hit = best if best is not None and d[best] <= PICK_RADIUS else None
        return hit, (float(np.clip(u, 0, 1)), float(np.clip(v, 0, 1)))

    def point_fraction(self, k: int, index: int) -> tuple[float, float]:
        """Where sample ``index`` is, as fractions of projection ``k`` (for tests)."""
        i, j = self.pairs[k]
        vx, vy = to_view(self.x[index, i], self.x[index, j])
        return float(vx / SIZE), float(vy / SIZE)
