"""The explorer end to end: ``cartonist explore`` in a subprocess, Debian's Chromium headless.

One server (80 samples, a custom metric, a fake OCP viewer port) is shared by
every test; each test opens its own page. Every request the page makes to
anything but the server is aborted and recorded, and must not happen (the
app works offline: no CDN). Screenshots go to ``test-artifacts/``.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import playwright.sync_api as playwright_api
import pytest

from .conftest import ARTIFACTS

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
# the flags this closed network needs (see the machine notes): no background connections
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
pytestmark = pytest.mark.browser


def panel_count(pattern) -> float:
    """A custom metric for the test server: the number of panels (fewer is better)."""
    return float(len(pattern.panels))


# -- the server ------------------------------------------------------------------------
class Server:
    def __init__(self, proc: subprocess.Popen, url: str, lines: list[str]) -> None:
        self.proc, self.url, self.lines = proc, url, lines


def _start(args: list[str], timeout: float = 180) -> Server:
    cmd = [sys.executable, "-m", "cartonist", "explore", *args, "--no-browser", "--no-progress", "--port", "0"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines: list[str] = []
    found = threading.Event()

    def pump():
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith("Cartonist explorer: http://"):
                found.set()

    threading.Thread(target=pump, daemon=True).start()
    deadline = time.monotonic() + timeout
    while not found.wait(0.2):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError("explorer did not start:\n" + "\n".join(lines))
    url = next(x for x in lines if x.startswith("Cartonist explorer: ")).split(": ", 1)[1].strip()
    return Server(proc, url, lines)


def _stop(server: Server) -> int:
    """Ctrl-C, as a user would; the exit code."""
    if server.proc.poll() is None:
        server.proc.send_signal(signal.SIGINT)
        try:
            server.proc.wait(30)
        except subprocess.TimeoutExpired:
            server.proc.kill()
            server.proc.wait(10)
            return -9
    return server.proc.returncode


class FakeViewer:
    """A TCP listener standing in for the OCP viewer: accepts and hangs up."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            conn.close()

    def close(self) -> None:
        try:
            self.sock.shutdown(socket.SHUT_RDWR)  # wakes the blocked accept()
        except OSError:
            pass
        self.sock.close()
        self.thread.join(5)


@pytest.fixture(scope="module")
def ocp_port():
    viewer = FakeViewer()
    yield viewer
    viewer.close()


@pytest.fixture(scope="module")
def server(ocp_port):
    srv = _start(["120x80x50", "--samples", "80", "--ocp-port", str(ocp_port.port),
                  "--metric", "panels=tests.test_explorer_e2e:panel_count:min"])
    yield srv
    code = _stop(srv)
    assert code == 0, "the explorer did not shut down cleanly:\n" + "\n".join(srv.lines[-30:])


@pytest.fixture(scope="module")
def browser():
    if not Path(CHROMIUM).exists():  # a failure, not a skip: these tests are requirements
        pytest.fail(f"{CHROMIUM} is missing: apt-get install -y chromium (.ci/run does)")
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Page:
    """A page on the explorer, with everything off-server blocked and recorded."""

    def __init__(self, browser, url: str, tmp: Path) -> None:
        self.ctx = browser.new_context(viewport={"width": 1440, "height": 900}, accept_downloads=True)
        self.blocked: list[str] = []
        self.errors: list[str] = []
        host = re.match(r"http://([^/]+)/", url).group(1)

        def route(r):
            u = r.request.url
            if re.match(rf"(http|ws)://{re.escape(host)}/", u) or u.startswith(("data:", "blob:")):
                r.continue_()
            else:
                self.blocked.append(u)
                r.abort()

        self.ctx.route("**/*", route)
        self.page = self.ctx.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(url)
        self.page.wait_for_selector("#pattern2d svg", timeout=30000)
        self.page.wait_for_function("() => window.trame && window.trame.state.get('fold_points').length > 0")
        self.tmp = tmp

    # -- reading the page
    def state(self, key: str):
        return self.page.evaluate("k => JSON.parse(JSON.stringify(window.trame.state.get(k)))", key)

    def design(self) -> str:
        return self.page.get_attribute("#pattern2d", "data-design")

    def actual(self, name: str) -> float:
        return float(self.page.inner_text(f"#row-{name} .cx-actual-norm"))

    def target(self, name: str) -> float:
        return float(self.page.inner_text(f"#row-{name} .cx-target-norm"))

    def wait_design_change(self, old: str, timeout: float = 15000) -> str:
        self.page.wait_for_function("old => document.querySelector('#pattern2d').dataset.design !== old", arg=old,
                                    timeout=timeout)
        return self.design()

    def settle(self, quiet: float = 0.4, timeout: float = 15.0) -> str:
        """Wait until the shown design has stayed the same for ``quiet`` seconds."""
        end = time.monotonic() + timeout
        last, since = self.design(), time.monotonic()
        while time.monotonic() < end:
            time.sleep(0.05)
            now = self.design()
            if now != last:
                last, since = now, time.monotonic()
            elif time.monotonic() - since >= quiet:
                return now
        raise AssertionError(f"the design kept changing for {timeout} s")

    def slider_key(self, name: str, key: str) -> None:
        thumb = self.page.locator(f"#slider-{name} [role=slider]")
        thumb.focus()
        self.page.keyboard.press(key)

    def shot(self, name: str) -> Path:
        ARTIFACTS.mkdir(exist_ok=True)
        p = ARTIFACTS / f"explorer-{name}.png"
        self.page.screenshot(path=str(p))
        return p

    def close(self) -> None:
        self.ctx.close()


@pytest.fixture
def page(browser, server, tmp_path):
    pg = Page(browser, server.url, tmp_path)
    yield pg
    blocked, errors = pg.blocked, [e for e in pg.errors if "GL Driver" not in e]
    pg.close()
    assert not blocked, f"the page asked for something off the server: {blocked}"
    assert not errors, f"console errors: {errors}"


def _decode_png(data: bytes) -> tuple[list[bytes], int]:
    """Rows of an 8-bit RGB or RGBA PNG (a screenshot), and bytes per pixel."""
    import struct
    import zlib

    pos, idat = 8, b""
    while pos < len(data):
        (n,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, _depth, ctype = struct.unpack(">IIBB", body[:10])
            bpp = {2: 3, 6: 4}[ctype]
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a_ = line[i - bpp] if i >= bpp else 0
            b_ = prev[i]
            c_ = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a_) & 255
            elif f == 2:
                line[i] = (line[i] + b_) & 255
            elif f == 3:
                line[i] = (line[i] + (a_ + b_) // 2) & 255
            elif f == 4:
                p_ = a_ + b_ - c_
                pa, pb, pc = abs(p_ - a_), abs(p_ - b_), abs(p_ - c_)
                line[i] = (line[i] + (a_ if pa <= pb and pa <= pc else b_ if pb <= pc else c_)) & 255
        rows.append(bytes(line))
        prev = line
    return rows, bpp


def _pixels(png: bytes) -> list[bytes]:
    rows, bpp = _decode_png(png)
    return [r[i:i + 3] for r in rows for i in range(0, len(r), bpp)]


def _png_diff(a: bytes, b: bytes) -> float:
    """Fraction of differing pixels of two same-size screenshots."""
    pa, pb = _pixels(a), _pixels(b)
    return sum(x != y for x, y in zip(pa, pb)) / max(len(pa), 1)


# -- tests -------------------------------------------------------------------------------
def test_page_loads_offline_with_every_part(page):
    p = page.page
    for sel in ("#scatter .cx-plot", "#slider-efficiency", "#slider-ease", "#slider-stability", "#metric-table",
                "#pattern2d svg", "#view3d canvas", "#fold-play", "#fold-step", "#fold-unstep", "#fold-slider",
                "#btn-random", "#btn-save", "#btn-load", "#input-box_l", "#btn-rebuild"):
        assert p.locator(sel).count() >= 1, sel
    assert p.locator("#scatter .cx-plot").count() == 3
    # the 2D view: cuts, dashed creases, grey overlap panels, labels
    svg = p.locator("#pattern2d svg")
    assert svg.locator(".cx-cuts path").count() >= 1
    assert svg.locator(".cx-creases").get_attribute("stroke-dasharray")
    fills = svg.locator(".cx-p").evaluate_all("els => els.map(e => [e.dataset.role, e.getAttribute('fill')])")
    grey = {r for r, f in fills if f == "#c9c9c9"}
    assert "glue_tab" in grey and not grey & {"bottom", "top", "front", "rear", "left", "right"}
    labels = svg.locator(".cx-labels text").all_text_contents()
    assert "front" in labels and set(labels) & {"glue tab", "tuck", "lock female", "dust flap"}  # faces and mechanisms
    # text: target and actual, raw and normalized, for every metric
    for name in ("efficiency", "ease", "stability", "panels"):
        row = p.locator(f"#row-{name}")
        assert re.fullmatch(r"[01]\.\d{3}", row.locator(".cx-target-norm").inner_text())
        assert re.fullmatch(r"[01]\.\d{3}", row.locator(".cx-actual-norm").inner_text())
        assert row.locator(".cx-actual-raw").inner_text() not in ("", "—")
    assert "mm²" in p.inner_text("#row-stability .cx-actual-raw")
    # the scatter marks the target and the current design
    assert p.locator("#plot-0 .cx-target").count() == 1 and p.locator("#plot-0 .cx-current").count() == 1
    # the 3D view draws something: its canvas is not one flat colour
    colours = set(_pixels(p.locator("#view3d canvas").screenshot()))
    assert len(colours) > 50, "the 3D view is blank"
    page.shot("overview")


def test_custom_metric_is_a_slider(page):
    p = page.page
    assert p.locator("#slider-panels [role=slider]").count() == 1
    assert "Panels" in p.inner_text("#metric-sliders")
    page.slider_key("panels", "Home")  # panel count: fewer is better, so 0 = the most panels
    p.wait_for_function("() => window.trame.state.get('targets').panels === 0")
    page.settle()
    many, before = page.actual("panels"), page.design()
    page.slider_key("panels", "End")
    page.wait_design_change(before)
    assert page.actual("panels") > many


def test_slider_moves_the_design_toward_the_target(page):
    p = page.page
    page.slider_key("efficiency", "Home")
    p.wait_for_function("() => window.trame.state.get('targets').efficiency === 0")
    page.settle()  # the nearest design for W = 0 is shown
    low_design, low_w = page.design(), page.actual("efficiency")
    assert page.target("efficiency") == 0.0
    page.slider_key("efficiency", "End")
    new = page.wait_design_change(low_design)
    high_w = page.actual("efficiency")
    assert page.target("efficiency") == 1.0
    assert new != low_design
    assert abs(1.0 - high_w) < abs(1.0 - low_w), (low_w, high_w)
    # live while dragging: a mouse drag along the track changes the design on the way
    track = p.locator("#slider-efficiency .v-slider-track").bounding_box()
    y = track["y"] + track["height"] / 2
    seen = set()
    p.mouse.move(track["x"] + track["width"] - 2, y)
    p.mouse.down()
    for k in range(12):
        p.mouse.move(track["x"] + track["width"] * (1 - (k + 1) / 12), y, steps=2)
        time.sleep(0.08)
        seen.add(page.design())
    p.mouse.up()
    time.sleep(0.5)
    seen.add(page.design())
    assert len(seen) >= 2, "the design did not change during the drag"
    assert page.target("efficiency") < 0.2
    page.shot("slider")


def test_random_design_changes_the_pattern(page):
    p = page.page
    before_id, before_svg = page.design(), p.inner_html("#pattern2d")
    p.click("#btn-random")
    after = page.wait_design_change(before_id)
    assert after != before_id
    assert p.inner_html("#pattern2d") != before_svg
    assert "Random design" in p.inner_text("#design-title")
    p.wait_for_timeout(300)
    page.shot("random")


def test_step_fold_and_unfold_change_the_3d_state(page):
    from cartonist import synthesize
    from cartonist.explorer.views import FoldMesh

    p = page.page
    # a known design whose first step turns a whole wall (the page state is shared: it may show anything)
    known = synthesize((120, 80, 50), seed=7)
    path = page.tmp / "seed7.json"
    path.write_text(known.design.to_json())
    p.set_input_files("#load-input", str(path))
    p.wait_for_function("() => document.querySelector('#design-title').innerText.includes('seed7.json')")
    label = "() => document.querySelector('#fold-label').innerText"
    p.locator("#fold-slider [role=slider]").focus()
    p.keyboard.press("Home")  # flat; the label is the server's answer
    p.wait_for_function(f"() => ({label})().startsWith('flat')")
    p.wait_for_timeout(300)
    flat_pts = page.state("fold_points")
    flat_img = p.locator("#view3d canvas").screenshot()
    p.click("#fold-step")
    p.wait_for_function(f"() => window.trame.state.get('fold_t') === 1 && ({label})().startsWith('step 1 of')",
                        timeout=10000)
    p.wait_for_timeout(300)
    one_pts = page.state("fold_points")
    one_img = p.locator("#view3d canvas").screenshot()
    assert len(one_pts) == len(flat_pts) and one_pts != flat_pts
    assert one_pts == FoldMesh(known).points(1.0)  # exactly the server's state after step 1
    moved = max(abs(a - b) for a, b in zip(one_pts, flat_pts))
    assert moved > 10  # mm: the first fold's panel turned about its crease (seed 7's is a glue tab)
    assert _png_diff(flat_img, one_img) > 0.002, "the 3D view did not redraw"
    assert p.inner_text("#fold-label").startswith("step 1 of")
    # the folding panel is green in 3D and in 2D
    colours = page.state("fold_colors")
    assert (76, 175, 80) in {tuple(colours[i:i + 3]) for i in range(0, len(colours), 3)}
    assert "fill:#9fd8a8" in page.state("hl_css")
    page.shot("step-fold")
    p.click("#fold-step")
    p.wait_for_function("() => window.trame.state.get('fold_t') === 2", timeout=10000)
    p.click("#fold-unstep")
    p.wait_for_function("() => window.trame.state.get('fold_t') === 1", timeout=10000)
    assert page.state("fold_points") == one_pts
    # play runs to the closed carton
    p.click("#fold-play")
    n = page.state("fold_n")
    p.wait_for_function(f"() => window.trame.state.get('fold_t') === {n}", timeout=30000)
    assert p.inner_text("#fold-label").startswith("closed")
    p.wait_for_timeout(300)
    page.shot("closed")


def test_save_gives_an_audited_design_and_load_shows_it_again(page):
    from cartonist.checks.audit import audit
    from cartonist.design.design import load_design
    from cartonist.layout.build import build_pattern

    p = page.page
    shown = page.design()
    p.click("#btn-save")
    p.wait_for_selector("#save-design")
    with p.expect_download() as dl:
        p.click("#save-design")
    path = page.tmp / "design.json"
    dl.value.save_as(path)
    assert dl.value.suggested_filename == "design.json"
    design = load_design(path)
    assert audit(build_pattern(design)).ok
    # the other files, by their magic
    magic = {"dxf": b"SECTION", "svg": b"<svg", "pdf": b"%PDF", "step": b"ISO-10303-21"}
    for fmt, head in magic.items():
        p.keyboard.press("Escape")
        p.click("#btn-save")
        p.wait_for_selector(f"#save-{fmt}")
        with p.expect_download(timeout=120000) as dl:
            p.click(f"#save-{fmt}")
        target = page.tmp / dl.value.suggested_filename
        dl.value.save_as(target)
        assert head in target.read_bytes()[:4000], fmt
    p.keyboard.press("Escape")
    # show something else, then load the saved file
    p.click("#btn-random")
    page.wait_design_change(shown)
    p.set_input_files("#load-input", str(path))
    back = page.wait_design_change(page.design())
    assert back == shown
    assert "Loaded design.json" in p.inner_text("#design-title")
    assert p.locator("#alert-error").count() == 0
    page.shot("loaded")


@pytest.mark.parametrize("name, content, message", [
    ("broken.json", b"{ this is not json", "not valid JSON"),
    ("other.json", json.dumps({"format": "cartonist-design", "version": 99}).encode(), "version"),
    ("huge.json", b" " * 1_000_001, "larger than"),
])
def test_malformed_upload_shows_an_error(page, name, content, message):
    p = page.page
    shown = page.design()
    p.set_input_files("#load-input", files=[{"name": name, "mimeType": "application/json", "buffer": content}])
    # the state is shared by every page: wait for this file's message, not an older one
    p.wait_for_function("name => (document.querySelector('#alert-error') || {}).innerText?.includes(name)",
                        arg=name, timeout=10000)
    text = p.inner_text("#alert-error")
    assert name in text and message in text, text
    assert page.design() == shown  # nothing else changed
    page.shot(f"upload-error-{name.split('.')[0]}")
    # the page still works
    p.click("#btn-random")
    page.wait_design_change(shown)
    # and a reload starts without the old error
    p.reload()
    p.wait_for_selector("#pattern2d svg", timeout=30000)
    p.wait_for_selector("#alert-error", state="detached", timeout=10000)


def test_click_in_the_scatter_moves_the_target_and_selects_designs(page):
    p = page.page
    box = p.locator("#plot-0").bounding_box()
    from cartonist.explorer.scatter import SIZE, to_view

    vx, vy = to_view(0.05, 0.95)  # far corner: W low, E high
    before = page.design()
    p.mouse.click(box["x"] + box["width"] * float(vx) / SIZE, box["y"] + box["height"] * float(vy) / SIZE)
    p.wait_for_function("() => Math.abs(window.trame.state.get('targets').efficiency - 0.05) < 0.02")
    t = page.state("targets")
    assert abs(t["ease"] - 0.95) < 0.02
    # clicking the current design's ring selects exactly that design: the target jumps onto it
    page.settle()
    ring = p.locator("#plot-0 .cx-current circle").first.bounding_box()
    cur = page.design()
    p.mouse.click(ring["x"] + ring["width"] / 2, ring["y"] + ring["height"] / 2)
    p.wait_for_function("() => document.querySelector('#design-title').innerText.startsWith('Design #')")
    assert page.settle() == cur
    for name in ("efficiency", "ease"):
        assert abs(page.target(name) - page.actual(name)) <= 0.001
    assert before is not None


def test_weights_steer_the_query(page):
    p = page.page
    for name in ("ease", "stability", "panels"):
        p.fill(f"#weight-{name}", "0")
    p.wait_for_function("() => ['ease', 'stability', 'panels'].every(n => +window.trame.state.get('weights')[n] === 0)")
    page.slider_key("efficiency", "End")
    # only W counts now: the design with the best W of the space, whatever the other targets
    p.wait_for_function("() => document.querySelector('#row-efficiency .cx-actual-norm').innerText === '1.000'",
                        timeout=10000)
    for name in ("ease", "stability", "panels"):
        p.fill(f"#weight-{name}", "1")
    p.wait_for_function("() => ['ease', 'stability', 'panels'].every(n => +window.trame.state.get('weights')[n] === 1)")


def test_browser_input_is_validated(page, server):
    p = page.page
    # out-of-range and junk slider values are clamped or ignored, never crash the server
    p.evaluate("() => window.trame.state.set('targets', {efficiency: 7, ease: 'lots', stability: null, evil: 1})")
    p.wait_for_function("() => window.trame.state.get('targets').efficiency === 1")
    t = page.state("targets")
    assert set(t) == {"efficiency", "ease", "stability", "panels"}
    assert all(isinstance(v, (int, float)) and 0 <= v <= 1 for v in t.values())
    # every key given: the answer must not depend on what an earlier page left behind
    p.evaluate("() => window.trame.state.set('weights', {efficiency: -5, ease: 1e9, stability: 1, panels: 1})")
    p.wait_for_function("() => JSON.stringify(window.trame.state.get('weights')) === "
                        "JSON.stringify({efficiency: 0, ease: 100, stability: 1, panels: 1})")
    p.evaluate("() => window.trame.state.set('weights', {efficiency: 1, ease: 1, stability: 1, panels: 1})")
    # a server-owned view cannot be written from the browser
    p.evaluate("() => window.trame.state.set('svg2d', '<b id=injected>not from the server</b>')")
    p.wait_for_function("() => window.trame.state.get('svg2d').startsWith('<svg')")
    p.wait_for_selector("#pattern2d svg")
    assert p.locator("#injected").count() == 0
    p.evaluate("() => window.trame.state.set('fold_t', 1e9)")
    p.wait_for_function("() => window.trame.state.get('fold_t') === window.trame.state.get('fold_n')")
    p.evaluate("() => window.trame.trigger('upload', [42, {not: 'text'}])")
    p.wait_for_selector("#alert-error")
    assert "not a text file" in p.inner_text("#alert-error")
    # downloads: only designs on show, only known formats; no paths
    base = server.url.rstrip("/")
    for bad in ("/cartonist/download/0123456789abcdef/design.json",
                f"/cartonist/download/{page.design()}/..%2f..%2fetc%2fpasswd",
                f"/cartonist/download/{page.design()}/exe"):
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(base + bad, timeout=10)
        assert e.value.code == 404
    ok = urllib.request.urlopen(f"{base}/cartonist/download/{page.design()}/design.json", timeout=10)
    assert json.loads(ok.read())["format"] == "cartonist-design"
    # other host names (DNS rebinding) and other origins are refused
    req = urllib.request.Request(base + "/", headers={"Host": "evil.example"})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=10)
    assert e.value.code == 403
    req = urllib.request.Request(base + "/paraview/", data=b"{}", headers={"Origin": "http://evil.example"})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=10)
    assert e.value.code == 403
    assert server.proc.poll() is None


def test_ocp_button_only_when_a_viewer_listens(page, ocp_port):
    p = page.page
    p.wait_for_selector("#btn-ocp", timeout=10000)
    # this "viewer" hangs up on everyone: sending is a message on the page, not a crash
    p.click("#btn-ocp")
    p.wait_for_function("() => (document.querySelector('#alert-error') || {}).innerText?.includes('viewer')",
                        timeout=60000)
    p.wait_for_function("() => window.trame.state.get('ocp_busy') === false")
    page.shot("ocp-refused")
    ocp_port.close()  # the viewer goes away
    p.wait_for_selector("#btn-ocp", state="detached", timeout=15000)


def test_box_size_change_rebuilds_the_space(page):
    p = page.page
    for key, value in (("box_l", "100"), ("box_w", "60"), ("box_h", "40"), ("samples", "30")):
        p.fill(f"#input-{key}", value)
    p.fill("#input-samples", "30")
    p.click("#btn-rebuild")
    p.wait_for_selector("#alert-build", timeout=10000)  # progress is shown
    assert "Sampling a design space for 100x60x40" in p.inner_text("#alert-build")
    page.shot("rebuilding")
    p.wait_for_function("() => document.querySelector('#space-info').innerText.startsWith('100 × 60 × 40')",
                        timeout=120000)
    assert p.locator("#alert-build").count() == 0
    assert "100 × 60 × 40 mm" in p.inner_text("#design-desc")
    info = p.inner_text("#space-info")
    assert " designs" in info and info.endswith("board fbb, 0.45 mm")  # the space's board
    # a bad size is a message, not a rebuild
    p.fill("#input-box_l", "-3")
    p.click("#btn-rebuild")
    p.wait_for_selector("#alert-error")
    assert "length must be a positive number" in p.inner_text("#alert-error")

def test_cancel_stops_the_rebuild_and_keeps_the_server_and_its_space(page, server):
    p = page.page
    info = p.inner_text("#space-info")
    for key, value in (("box_l", "110"), ("box_w", "70"), ("box_h", "45"), ("samples", "3000")):
        p.fill(f"#input-{key}", value)
    p.click("#btn-rebuild")
    p.wait_for_selector("#alert-build", timeout=10000)
    p.wait_for_function("() => window.trame.state.get('build_progress') > 0", timeout=60000)
    p.click("#btn-cancel")
    p.wait_for_function("() => window.trame.state.get('message') === 'Rebuild cancelled'", timeout=10000)
    time.sleep(2)  # Cancel's signal to the build must not reach the server
    assert server.proc.poll() is None, "the server stopped:\n" + "\n".join(server.lines[-20:])
    assert p.locator("#alert-build").count() == 0 and p.inner_text("#space-info") == info
    before = page.design()
    p.click("#btn-random")
    assert page.wait_design_change(before) != before  # the old space still answers



def test_explore_this_size_keeps_the_loaded_design_and_the_notice_goes_with_it(page):
    from cartonist import synthesize

    p = page.page
    p.fill("#input-samples", "30")
    other = page.tmp / "other.json"
    other.write_text(synthesize((90, 60, 40), seed=3).design.to_json())
    before = page.design()
    p.set_input_files("#load-input", str(other))
    loaded = page.wait_design_change(before)
    p.wait_for_selector("#alert-notice")
    assert "90 × 60 × 40" in p.inner_text("#alert-notice")
    p.click("#btn-notice-size")
    p.wait_for_function("() => document.querySelector('#space-info').innerText.startsWith('90 × 60 × 40')",
                        timeout=120000)
    assert page.settle() == loaded  # still the user's design, now inside its own space
    assert "Loaded other.json" in p.inner_text("#design-title")
    assert re.fullmatch(r"[01]\.\d{3}", p.locator("#row-efficiency .cx-actual-norm").inner_text())
    assert p.locator("#alert-notice").count() == 0
    # a design for another size again: once a slider brings a design of the space, the notice goes
    third = page.tmp / "third.json"
    third.write_text(synthesize((120, 80, 50), seed=1).design.to_json())
    p.set_input_files("#load-input", str(third))
    shown = page.wait_design_change(loaded)
    p.wait_for_selector("#alert-notice")
    page.slider_key("efficiency", "Home" if page.target("efficiency") > 0.5 else "End")
    page.wait_design_change(shown)
    p.wait_for_selector("#alert-notice", state="detached", timeout=10000)
