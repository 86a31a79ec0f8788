"""Latency of the explorer: from a slider change to the updated 2D and 3D views, in the browser.

Starts ``cartonist explore`` on a fresh space, opens it in Debian's Chromium
(headless, Playwright, the same flags as the tests) and clicks the three
metric sliders at random places, one change at a time. For each change the
page records, with ``performance.now()``:

* ``start``: the ``pointerdown`` on the slider track (capture phase, before
  Vuetify moves the thumb and the new target goes to the server);
* ``2d``: the dieline's ``data-design`` attribute changing (a
  ``MutationObserver``: the new SVG is in the DOM);
* ``3d``: the first vtk.js ``render()`` of the 3D view after its ``data-rev``
  changed (the new fold mesh is drawn);
* ``frame``: the next ``requestAnimationFrame`` after both, the frame that
  shows them.

The latency of a change is ``frame - start``. Changes whose nearest design
stays the same (no view to update) are counted but not timed. Prints p50,
p90, p99 and the mean over the timed changes; the bar is p50 <= 150 ms.

    .venv/bin/python benchmarks/explorer_latency.py [--samples 2000] [--changes 60]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]

INSTRUMENT = """
() => {
  const L = window.__lat = { start: 0, t2d: 0, t3d: 0, frame: 0, rev: null, design: null, armed: false };
  const view = window.trame.refs.view3d.$.provides.view;
  const render = view.render;
  view.render = function (...args) {
    const out = render.apply(this, args);
    if (L.armed && !L.t3d && L.rev !== null &&
        document.querySelector('#view3d').dataset.rev !== L.rev) L.t3d = performance.now();
    return out;
  };
  new MutationObserver(() => {
    if (L.armed && !L.t2d && document.querySelector('#pattern2d').dataset.design !== L.design)
      L.t2d = performance.now();
  }).observe(document.querySelector('#pattern2d'), { attributes: true, childList: true });
  for (const el of document.querySelectorAll('#metric-sliders [id^=slider-]')) {
    el.addEventListener('pointerdown', () => {
      L.start = performance.now(); L.t2d = 0; L.t3d = 0; L.frame = 0;
      L.rev = document.querySelector('#view3d').dataset.rev;
      L.design = document.querySelector('#pattern2d').dataset.design;
      L.armed = true;
    }, true);
  }
  return true;
}
"""

WAIT = """
() => new Promise(resolve => {
  const L = window.__lat;
  const t0 = performance.now();
  function poll() {
    if (L.t2d && L.t3d) {
      requestAnimationFrame(() => { L.frame = performance.now(); L.armed = false;
        resolve({ changed: true, total: L.frame - L.start, t2d: L.t2d - L.start, t3d: L.t3d - L.start }); });
    } else if (performance.now() - t0 > 1500) {
      L.armed = false;
      resolve({ changed: false });
    } else {
      setTimeout(poll, 2);
    }
  }
  poll();
})
"""


def start_server(samples: int, seed: int) -> tuple[subprocess.Popen, str]:
    cmd = [sys.executable, "-m", "cartonist", "explore", "120x80x50", "--samples", str(samples), "--seed", str(seed),
           "--no-browser", "--no-progress", "--port", "0", "--ocp-port", "1"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    url: list[str] = []
    ready = threading.Event()

    def pump():
        for line in proc.stdout:
            if line.startswith("Cartonist explorer: "):
                url.append(line.split(": ", 1)[1].strip())
                ready.set()

    threading.Thread(target=pump, daemon=True).start()
    if not ready.wait(900):
        proc.kill()
        raise SystemExit("the explorer did not start")
    return proc, url[0]


def percentile(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=2000, help="designs in the space (default 2000)")
    ap.add_argument("--changes", type=int, default=60, help="timed slider changes (default 60, at least 50)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    t0 = time.perf_counter()
    proc, url = start_server(args.samples, args.seed)
    print(f"space of {args.samples} samples built and served in {time.perf_counter() - t0:.1f} s: {url}")
    rng = random.Random(args.seed)
    timed: list[dict] = []
    unchanged = 0
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1440, "height": 900})
            page.goto(url)
            page.wait_for_selector("#pattern2d svg", timeout=60000)
            page.wait_for_function("() => window.trame && window.trame.refs.view3d")
            page.wait_for_timeout(1500)
            page.evaluate(INSTRUMENT)
            tracks = {n: page.locator(f"#slider-{n} .v-slider-track").bounding_box()
                      for n in ("efficiency", "ease", "stability")}
            attempts = 0
            while len(timed) < args.changes and attempts < args.changes * 5:
                attempts += 1
                name = rng.choice(list(tracks))
                box = tracks[name]
                x = box["x"] + box["width"] * rng.uniform(0.02, 0.98)
                y = box["y"] + box["height"] / 2
                page.mouse.move(x, y)
                page.mouse.down()
                page.mouse.up()
                r = page.evaluate(WAIT)
                if r["changed"]:
                    r["slider"] = name
                    timed.append(r)
                else:
                    unchanged += 1
                page.wait_for_timeout(150)
            browser.close()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
    if len(timed) < 50:
        print(f"only {len(timed)} changes were timed", file=sys.stderr)
        return 1
    total = [r["total"] for r in timed]
    out = {
        "samples": args.samples, "changes": len(timed), "unchanged": unchanged,
        "p50_ms": round(percentile(total, 0.5), 1), "p90_ms": round(percentile(total, 0.9), 1),
        "p99_ms": round(percentile(total, 0.99), 1), "mean_ms": round(statistics.fmean(total), 1),
        "p50_2d_ms": round(percentile([r["t2d"] for r in timed], 0.5), 1),
        "p50_3d_ms": round(percentile([r["t3d"] for r in timed], 0.5), 1),
    }
    print(f"{out['changes']} slider changes that changed the design ({unchanged} more left it as it was)")
    print(f"slider change -> 2D and 3D views updated and painted: p50 {out['p50_ms']} ms, p90 {out['p90_ms']} ms, "
          f"p99 {out['p99_ms']} ms, mean {out['mean_ms']} ms")
    print(f"  2D dieline in the DOM: p50 {out['p50_2d_ms']} ms; 3D view rendered: p50 {out['p50_3d_ms']} ms")
    print(f"bar p50 <= 150 ms: {'met' if out['p50_ms'] <= 150 else 'NOT met'}")
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": out, "changes": timed}, indent=1))
    return 0 if out["p50_ms"] <= 150 else 1


if __name__ == "__main__":
    sys.exit(main())
