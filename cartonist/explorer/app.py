"""The explorer web app (paper, Fig. 2), built with trame (Vue 3, Vuetify 3, vtk.js).

Layout, top to bottom: an app bar with the actions (Random design, Save, Load,
Send to OCP viewer); the design space as three linked 2D projections (click a
point to select its design, or empty paper to move the target there) beside
the sliders, the target-versus-actual table with the metric weights, and the
box size; then the dieline (2D) and the folding carton (3D, vtk.js rendering
in the browser) side by side.

Every value from the browser is validated in :mod:`cartonist.explorer.session`
before use. The only HTTP routes added to trame's are the downloads
(``/cartonist/download/<design id>/<format>``: the id must be one of the
designs recently shown, the format one of a fixed list, so no browser input
names a server path) and the launcher answer trame's client asks for first.
Requests whose ``Host`` does not name the server, or whose ``Origin`` is
another site, are refused on every route (no DNS rebinding; see
:mod:`cartonist.explorer.guard`).
"""

from __future__ import annotations

import asyncio
import importlib.util
import os
import shutil
import tempfile
import time
import warnings
import webbrowser
from collections import OrderedDict
from pathlib import Path
from typing import Any

os.environ.setdefault("TRAME_ARGS", "")  # trame must not parse cartonist's command line

from trame.app import get_server  # noqa: E402

from cartonist.design.design import MAX_FILE_BYTES, DesignError  # noqa: E402
from cartonist.explorer.builder import SpaceBuild  # noqa: E402
from cartonist.explorer.guard import allowed_names  # noqa: E402
from cartonist.explorer.playback import PlaybackMixin  # noqa: E402
from cartonist.explorer.routes import install  # noqa: E402
from cartonist.explorer.scatter import Scatter  # noqa: E402
from cartonist.explorer.session import DesignView, Session, parse_dims, parse_number, parse_samples  # noqa: E402
from cartonist.explorer.ui import build_page  # noqa: E402
from cartonist.explorer.views import highlight_css  # noqa: E402

#: default fold progress (fraction of the steps) shown for a new design
DEFAULT_FOLD = 0.55
#: state keys the browser may write (each validated); every other key is the server's
CLIENT_KEYS = frozenset({"targets", "weights", "fold_t", "box_l", "box_w", "box_h", "samples", "show_message"})

class ExplorerApp(PlaybackMixin):
    """The explorer over one design space (replaced when the box size changes).

    Args:
        space: a :class:`cartonist.space.space.DesignSpace`.
        host, port: where to listen (loopback and a free port by default).
        allow_hosts: more host names the server answers to besides the loopback
            names and ``host`` (see :mod:`cartonist.explorer.guard`).
        ocp_port: the OCP viewer's port to probe (default ``OCP_PORT`` or 3939).
        samples, seed, workers: how a rebuild from the page samples.
        open_browser: open the system browser once the server is up.
    """

    def __init__(self, space, *, host: str = "127.0.0.1", port: int = 0, ocp_port: int | None = None,
                 samples: int | None = None, seed: int = 0, workers: int | None = None,
                 open_browser: bool = False, name: str = "cartonist-explorer", allow_hosts=()) -> None:
        self.host, self.port = host, int(port)
        self.allow_hosts = tuple(allow_hosts)
        allowed_names(host, self.allow_hosts)  # bad names fail here, before the server starts
        self.ocp_port = int(ocp_port) if ocp_port else int(os.environ.get("OCP_PORT", "") or 3939)
        self.seed, self.workers = int(seed), workers
        self.samples = int(samples) if samples else int(getattr(space, "n_samples", len(space)))
        self.open_browser = open_browser
        self.server = get_server(name, client_type="vue3")
        self.state, self.ctrl = self.server.state, self.server.controller
        self.session = Session(space)
        self.scatter = self._make_scatter(space)
        self.fold_t = 0.0
        self._fold_goal: float | None = None
        self._fold_task: asyncio.Task | None = None
        self._query_task: asyncio.Task | None = None
        self._query_dirty = False
        self._recent: OrderedDict[str, DesignView] = OrderedDict()
        self._rev = 0
        self._build: SpaceBuild | None = None
        self._current: DesignView = None  # type: ignore[assignment]  # shown in _init_state, before any use
        self._keep: tuple[Any, str] | None = None  # a loaded design to show again once a rebuild for its size is done
        self.layout: Any = None  # the page, once built
        self._fitted = None  # the (lo, hi) box the 3D camera was last fitted to
        self._build_task: asyncio.Task | None = None
        self._tmp = Path(tempfile.mkdtemp(prefix="cartonist-explorer-"))
        self._active: tuple[int, ...] = ()
        self._ocp = importlib.util.find_spec("cartonist.api.viewer") is not None
        self.url = ""
        self._init_state()
        build_page(self)
        self._bind()

    # -- setup ------------------------------------------------------------------
    def _make_scatter(self, space) -> Scatter:
        from cartonist.styles.compare import space_standards

        labels = [f"{m['label']} {m['symbol']}".strip() for m in self.session.meta]
        names = self.session.names
        standards = space_standards(space, names)  # the standard styles for the space's box, marked by name
        return Scatter(space.normalized, names, labels, standards=standards)

    def _init_state(self) -> None:
        s = self.state
        s.trame__title = "Cartonist explorer"
        self._owned: dict = {}
        self._put(**{
            "metrics": self.session.meta,
            "targets": dict(self.session.target),
            "weights": dict(self.session.weights),
            "rows": [],
            "scatter_base": [],
            "scatter_marks": [],
            "scatter_titles": [],
            "svg2d": "",
            "hl_css": "",
            "design_title": "",
            "design_desc": "",
            "design_ident": "",
            "design_facts": "",
            "design_seed": "",
            "downloads": [],
            "fold_points": [],
            "fold_polys": [],
            "fold_lines": [],
            "fold_colors": [],
            "fold_t": 0.0,
            "fold_n": 1,
            "fold_label": "",
            "fold_playing": False,
            "view_rev": 0,
            "space_info": "",
            "box_l": 0.0, "box_w": 0.0, "box_h": 0.0,
            "samples": self.samples,
            "building": False,
            "build_progress": 0,
            "build_text": "",
            "error": "",
            "notice": "",
            "notice_dims": None,
            "message": "",
            "show_message": False,
            "ocp_available": False,
            "ocp_busy": False,
            "save_busy": "",
            "upload_limit": MAX_FILE_BYTES,
        })
        self._space_changed(reset_view=False)
        self._show(self.session.current, fold=DEFAULT_FOLD)

    def _bind(self) -> None:
        s, c = self.state, self.ctrl
        s.change("targets")(self._on_targets)
        s.change("weights")(self._on_weights)
        s.change("fold_t")(self._on_fold_t)
        self.server.trigger("upload")(self.upload)
        self.server.trigger("upload_rejected")(self.upload_rejected)
        for key in sorted(set(self._owned) - CLIENT_KEYS):
            s.change(key)(self._guard(key))
        c.on_server_bind.add(lambda wslink_server: install(self, wslink_server))
        c.on_server_ready.add(self._on_ready)
        c.on_client_connected.add(self._on_client)
        c.on_server_exited.add(self._on_exit)

    def _guard(self, key: str):
        """Undo a browser's write to a key only the server sets (``error`` and
        ``notice`` may be cleared by their close buttons)."""
        def check(**state):
            value = state.get(key)
            if key in ("error", "notice") and value == "":
                self._owned[key] = ""
                return
            if key in self._owned and value != self._owned[key]:
                self.state[key] = self._owned[key]
        return check

    def _put(self, **values) -> None:
        """Set server-owned state (remembered, so browser writes can be undone)."""
        self._owned.update(values)
        self.state.update(values)

    # -- server life cycle ----------------------------------------------------------
    def _on_ready(self, **_) -> None:
        self.port = self.server.port
        shown = self.host if ":" not in self.host else f"[{self.host}]"
        self.url = f"http://{shown}:{self.port}/"
        print(f"Cartonist explorer: {self.url}", flush=True)
        if self._ocp:
            asyncio.ensure_future(self._watch_ocp())
        if self.open_browser:
            try:
                webbrowser.open(self.url)
            except Exception:  # noqa: BLE001 - no browser is not an error
                pass

    def _on_client(self, **_) -> None:
        # a new page (or a reload) starts without the last page's error banner
        with self.state:
            self._put(error="")
        asyncio.ensure_future(self._fit_later())

    async def _fit_later(self) -> None:
        await asyncio.sleep(0.6)
        self.reset_camera()

    def _on_exit(self, **_) -> None:
        self.close()

    def close(self) -> None:
        if self._build is not None:
            self._build.cancel()
            self._build = None
        shutil.rmtree(self._tmp, ignore_errors=True)

    def start(self, **kwargs) -> None:
        """Serve until interrupted (blocking)."""
        try:
            self.server.start(port=self.port, host=self.host, open_browser=False, show_connection_info=False,
                              timeout=0, **kwargs)
        finally:
            self.close()

    # -- showing a design -------------------------------------------------------------
    def _space_changed(self, reset_view: bool = True) -> None:
        sp = self.session.space
        d = sp.dims
        self._put(**{
            "metrics": self.session.meta,
            "targets": dict(self.session.target),
            "weights": dict(self.session.weights),
            "scatter_base": [self.scatter.base_svg(k) for k in range(len(self.scatter.pairs))],
            "space_info": f"{d.length:g} × {d.width:g} × {d.height:g} mm · {len(sp)} designs"
                          + (f" · board {sp.board.describe()}" if getattr(sp, "board", None) is not None else ""),
            "box_l": d.length, "box_w": d.width, "box_h": d.height,
        })
        if reset_view:
            self.reset_camera()

    def _show(self, view: DesignView, fold: float | None = None) -> None:
        """Make ``view`` the current design and push everything the page shows of it."""
        old = self._current
        self._current = view
        self.session.current = view
        mesh = view.mesh
        if fold is not None:
            frac = fold
        elif old is not None and old.mesh.n_steps:
            frac = self.fold_t / old.mesh.n_steps
        else:
            frac = DEFAULT_FOLD
        self.fold_t = mesh.clamp(round(frac * mesh.n_steps, 2))
        self._active = mesh.active(self.fold_t)
        self._recent[view.ident] = view
        self._recent.move_to_end(view.ident)
        while len(self._recent) > 32:
            self._recent.popitem(last=False)
        self._rev += 1
        d = view.design
        self._put(**{
            "svg2d": view.svg,
            "hl_css": f"<style>{highlight_css(self._active)}</style>",
            "design_title": view.title,
            "design_desc": f"{d.dims.length:g} × {d.dims.width:g} × {d.dims.height:g} mm · {_describe(view)}",
            "design_ident": view.ident,
            "design_facts": _facts(view),
            "design_seed": "" if d.seed is None else str(d.seed),
            "downloads": self._downloads(view),
            "fold_polys": mesh.polys,
            "fold_lines": mesh.lines,
            "fold_colors": mesh.colors(self._active),
            "fold_points": mesh.points(self.fold_t),
            "fold_n": max(mesh.n_steps, 1),
            "fold_t": self.fold_t,
            "fold_label": mesh.label(self.fold_t),
            "view_rev": self._rev,
        })
        self._push_text()
        if old is not None and old is not view:
            self._refit_if_needed()

    def _push_text(self) -> None:
        target = [self.session.target[n] for n in self.session.names]
        cur = self.session.current_vector()
        self._put(**{
            "rows": self.session.rows(),
            "scatter_marks": [self.scatter.marks_svg(k, target, cur) for k in range(len(self.scatter.pairs))],
        })

    def _downloads(self, view: DesignView) -> list[dict]:
        from cartonist.exchange import FORMATS, default_filename

        base = f"cartonist/download/{view.ident}"
        out = [{"key": "design", "label": "Design (design.json)", "file": "design.json",
                "href": f"{base}/design.json", "icon": "mdi-code-json"}]
        icons = {"dxf": "mdi-vector-square", "svg": "mdi-svg", "pdf": "mdi-file-pdf-box", "step": "mdi-cube-outline",
                 "step-flat": "mdi-cube-unfolded", "cf2": "mdi-file-cad", "fold": "mdi-origami"}
        labels = {"dxf": "DXF dieline", "svg": "SVG dieline (laser)", "pdf": "PDF, 1:1 to print",
                  "step": "STEP, folded carton", "step-flat": "STEP, flat sheet", "cf2": "CF2 (die makers)",
                  "fold": "FOLD crease pattern"}
        order = ["dxf", "svg", "pdf", "step", "step-flat", "cf2", "fold"]
        for fmt in sorted(FORMATS, key=lambda f: order.index(f) if f in order else len(order)):
            out.append({"key": fmt, "label": labels.get(fmt, fmt.upper()), "file": default_filename(fmt),
                        "href": f"{base}/{fmt}", "icon": icons.get(fmt, "mdi-file-outline")})
        return out

    # -- targets and weights --------------------------------------------------------------
    def _on_targets(self, targets, **_) -> None:
        before = dict(self.session.target)
        clean = self.session.set_target(targets)
        if not isinstance(targets, dict) or any(targets.get(n) != clean[n] for n in clean) or len(targets) != len(clean):
            self.state.targets = clean  # put the clamped values back on the sliders
        if clean != before:
            self._schedule_query()

    def _on_weights(self, weights, **_) -> None:
        before = dict(self.session.weights)
        clean = self.session.set_weights(weights)
        if isinstance(weights, dict):
            asked = {n: parse_number(weights.get(n)) for n in clean}
            clamped = any(v is not None and v != clean[n] for n, v in asked.items())
            if clamped:  # out of range, or all zero: show what is used (a field being typed in is left alone)
                self.state.weights = {n: weights[n] if n in weights and asked[n] is None else clean[n]
                                      for n in clean}
                if all(v == 0 for v in asked.values() if v is not None):
                    self._message("At least one weight must be above 0")
        else:
            self.state.weights = clean
        if clean != before:
            self._schedule_query()

    def _schedule_query(self) -> None:
        """Find the nearest design soon; changes arriving meanwhile are coalesced."""
        self._query_dirty = True
        if self._query_task is None or self._query_task.done():
            self._query_task = asyncio.ensure_future(self._run_queries())

    async def _run_queries(self) -> None:
        while self._query_dirty:
            self._query_dirty = False
            try:
                with self.state:
                    view = self.session.nearest()
                    if view is self._current:
                        self._push_text()
                    else:
                        self._clear_notice()
                        self._show(view)
            except Exception as e:  # noqa: BLE001 - shown, never a dead page
                with self.state:
                    self._put(error=f"query failed: {e}")
            await asyncio.sleep(0)

    # -- actions ----------------------------------------------------------------------------
    def on_random(self, *_) -> None:
        try:
            view = self.session.random_design()
        except ValueError as e:
            self._put(error=str(e))
            return
        self._clear_notice()
        self._show(view)

    def _clear_notice(self) -> None:
        """The notice is about a loaded design: it goes when another is shown."""
        self._put(notice="", notice_dims=None)

    def on_plot_click(self, k=None, fx=None, fy=None, *_) -> None:
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(self.scatter.pairs):
            return
        fx, fy = parse_number(fx), parse_number(fy)
        if fx is None or fy is None or not (-0.1 <= fx <= 1.1 and -0.1 <= fy <= 1.1):
            return
        hit, (u, v) = self.scatter.pick(k, fx, fy)
        if hit is not None:
            view = self.session.select(hit)
            self.state.targets = dict(self.session.target)
            self._clear_notice()
            self._show(view)
            return
        i, j = self.scatter.pairs[k]
        names = self.session.names
        self.session.target[names[i]] = u
        self.session.target[names[j]] = v
        self.state.targets = dict(self.session.target)
        self._schedule_query()

    def upload(self, name=None, text=None, *_) -> None:
        """A design.json from the browser (size-checked there and here)."""
        from cartonist.explorer.session import parse_upload

        try:
            shown, design = parse_upload(name, text)
            view = self.session.load(design, shown)
        except DesignError as e:
            self._put(error=str(e))
            return
        except Exception as e:  # noqa: BLE001 - a design that cannot be built: a message, not a crash
            self._put(error=f"cannot show this design: {e}")
            return
        self._put(error="")
        if design.dims != self.session.dims:
            d = design.dims
            self._put(notice=f"This design is for a {d.length:g} × {d.width:g} × {d.height:g} mm box; "
                             f"the design space is for {self.session.dims} mm. Its normalized values are not shown.")
            self._put(notice_dims=[d.length, d.width, d.height])
        else:
            self._clear_notice()
        self._show(view)
        self._message(f"Loaded {shown}")

    def upload_rejected(self, name=None, size=None, *_) -> None:
        shown = name if isinstance(name, str) else "file"
        shown = shown[:80]
        if isinstance(size, (int, float)) and size > 0:
            self._put(error=f"{shown}: larger than {MAX_FILE_BYTES} bytes; not a design file")
        else:
            self._put(error=f"{shown}: cannot read the file")

    def _message(self, text: str) -> None:
        self._put(message=text)
        self.state.show_message = True
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            return

        def hide():
            if self._owned.get("message") == text:
                with self.state:
                    self.state.show_message = False
        loop.call_later(4.0, hide)

    # -- OCP viewer --------------------------------------------------------------------------------
    async def _watch_ocp(self) -> None:
        while True:
            ok = False
            try:
                _, w = await asyncio.wait_for(asyncio.open_connection("127.0.0.1", self.ocp_port), 0.5)
                w.close()
                ok = True
            except (OSError, asyncio.TimeoutError):
                ok = False
            if ok != self.state.ocp_available:
                with self.state:
                    self._put(ocp_available=ok)
            await asyncio.sleep(2.0)

    async def on_send_ocp(self, *_) -> None:
        view, t = self._current, self.fold_t
        with self.state:
            self._put(ocp_busy=True)
        loop = asyncio.get_running_loop()

        def send():
            from cartonist.api.viewer import show

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                show(view.pattern, t=t, port=self.ocp_port)
            return [str(w.message) for w in caught if "viewer" in str(w.message).lower()]

        try:
            problems = await loop.run_in_executor(None, send)
        except Exception as e:  # noqa: BLE001
            problems = [str(e)]
        with self.state:
            self._put(ocp_busy=False)
            if problems:
                self._put(error=problems[0])
            else:
                self._message("Sent to the OCP viewer")

    # -- rebuilding the space --------------------------------------------------------------------------
    def on_explore_notice_dims(self, *_) -> None:
        d = self.state.notice_dims
        if isinstance(d, list) and len(d) == 3:
            self.state.box_l, self.state.box_w, self.state.box_h = d
            self._clear_notice()
            cur = self._current
            self.on_rebuild()
            if self._build is not None and cur is not None and cur.source == "loaded":
                self._keep = (cur.design, cur.name)  # shown again, with its normalized values, in the new space

    def on_rebuild(self, *_) -> None:
        if self._build is not None:
            return
        self._keep = None
        s = self.state
        try:
            dims = parse_dims(s.box_l, s.box_w, s.box_h)
            n = parse_samples(s.samples)
        except ValueError as e:
            self._put(error=str(e))
            return
        self._put(error="")
        sp = self.session.space
        metrics = tuple(m for m in self.session.names if _registered(m)) or ("efficiency", "ease", "stability")
        self._build = SpaceBuild(dims, n, self.seed, metrics, getattr(sp, "ease_weights", None), self.workers,
                                 self._tmp, board=getattr(sp, "board", None))
        self.samples = n
        self._put(**{"building": True, "build_progress": 0,
                  "build_text": f"Sampling a design space for {dims} mm: 0 of {n} designs…"})
        self._build_task = asyncio.ensure_future(self._watch_build(dims, n))

    def on_cancel_build(self, *_) -> None:
        b, self._build = self._build, None
        if b is not None:
            b.cancel()
        with self.state:
            self._put(building=False)
            self._message("Rebuild cancelled")

    async def _watch_build(self, dims, n: int) -> None:
        b = self._build
        started = time.perf_counter()
        while b is not None and b is self._build and not b.done():
            await asyncio.sleep(0.3)
            done = b.progress()
            el = time.perf_counter() - started
            eta = f", about {max(0, el / done * (n - done)):.0f} s left" if done > n * 0.05 else ""
            with self.state:
                self._put(build_progress=100.0 * done / n)
                self._put(build_text=f"Sampling a design space for {dims} mm: {done} of {n} designs{eta}…")
        if b is None or b is not self._build:
            return  # cancelled
        self._build = None
        try:
            space = await asyncio.get_running_loop().run_in_executor(None, b.result)
        except ValueError as e:
            with self.state:
                self._put(building=False)
                self._put(error=f"could not build the space: {e}")
            return
        with self.state:
            self._put(building=False)
            target, weights = dict(self.session.target), dict(self.session.weights)
            self.session = Session(space, target=target, weights=weights)
            self.scatter = self._make_scatter(space)
            self._space_changed(reset_view=False)
            keep, self._keep = self._keep, None
            view = self.session.current
            if keep is not None and keep[0].dims == space.dims:
                view = self.session.load(*keep)
            self._show(view, fold=DEFAULT_FOLD)
            self.reset_camera()
            self._message(f"Design space ready: {len(space)} designs for {space.dims} mm")


def _registered(name: str) -> bool:
    from cartonist.checks.metrics import metric_names

    return name in metric_names()


def _facts(view: DesignView) -> str:
    x0, y0, x1, y1 = view.pattern.bounds
    seed = f" · seed {view.design.seed}" if view.design.seed is not None else ""
    return (f"flat {x1 - x0:.0f} × {y1 - y0:.0f} mm, {view.pattern.area / 100:.0f} cm² of board · "
            f"{len(view.pattern.panels)} panels · {view.mesh.n_steps} folding steps · "
            f"assembly {view.assembly.replace('_', '-')} · board {view.design.board.describe()}{seed}")


def _describe(view: DesignView) -> str:
    from cartonist.design.describe import describe
    from cartonist.styles import STYLES, style_of

    style = style_of(view.design)  # a standard style by its structure (cartonist.styles)
    return describe(view.design) + ("" if style is None else f" · standard style {style} ({STYLES[style].label})")


def serve(space, **kwargs) -> ExplorerApp:
    """Create the explorer for ``space`` and serve it (blocking); see :class:`ExplorerApp`."""
    app = ExplorerApp(space, **kwargs)
    app.start()
    return app
