#!/usr/bin/env python3
"""twin_view in a real browser: Debian's headless Chromium, driven through the
DevTools protocol, checks the page itself.

  twin_view_browser_test.py --bin build/bin --domain 107 --out DIR

It starts eight realtime twins (arm0 ... arm7, 100 Hz) and twin_view, loads
the page, and checks through the page that:
  - every twin is listed, and the step shown advances;
  - switching to another twin shows that twin's states;
  - bad input in the form is refused by the service with the twin's own rules and messages, and nothing reaches the twin;
  - a disturbance submitted from the form reaches the twin: its status,
    read by twinctl (another DDS client), shows it held;
and it prints the page's frame rate and state rate at 100 Hz states, the
CPU twin_view used while streaming, and saves a screenshot (DIR/twin_view.png).
Everything it started is stopped on exit. Exit 77 (ctest: skipped), with the
reason, when Chromium or python3-websocket is not installed.

  twin_view_browser_test.py --shoot URL --wait S --out DIR [--twin ID]

only loads a running twin_view's page, waits S seconds and saves
DIR/twin_view.png (how docs/images/twin_view_training.png was made).
"""

import argparse
import base64
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from armtwin_tools import procs  # noqa: E402
from armtwin_tools.procs import cpu_seconds  # noqa: E402

SKIP = 77


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(what, check, timeout=30.0, every=0.1):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def http_json(url, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as r:
        return json.loads(r.read())


class Browser:
    """One headless Chromium page, spoken to over the DevTools protocol."""

    def __init__(self, websocket, workdir, chromium):
        self.profile = tempfile.mkdtemp(prefix="chromium-", dir=workdir)
        port = free_port()
        self.process = subprocess.Popen(
            [chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-extensions", "--disable-dev-shm-usage", f"--user-data-dir={self.profile}",
             f"--remote-debugging-port={port}",
             # Chromium 111 and later refuse a DevTools websocket whose
             # Origin they were not told of (the 403 of bookworm's 150);
             # the client sends none, and this one is allowed besides.
             f"--remote-allow-origins=http://127.0.0.1:{port}", "--window-size=1280,900", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(workdir, "chromium.log"), "w"))
        pages = wait_for("Chromium's DevTools endpoint", lambda: self._pages(port), timeout=60)
        self.ws = websocket.create_connection(pages[0]["webSocketDebuggerUrl"], timeout=30, suppress_origin=True)
        self.next_id = 0

    @staticmethod
    def _pages(port):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=2) as r:
                return [t for t in json.loads(r.read()) if t.get("type") == "page"]
        except OSError:
            return None

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise AssertionError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def eval(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise AssertionError(f"page error in {expression!r}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def close(self):
        try:
            self.ws.close()
        except Exception:
            pass
        procs.stop([self.process])
        shutil.rmtree(self.profile, ignore_errors=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--domain", type=int, default=107)
    parser.add_argument("--out", required=True)
    parser.add_argument("--twins", type=int, default=8)
    parser.add_argument("--shoot", metavar="URL", help="only a screenshot of a running twin_view's page")
    parser.add_argument("--wait", type=float, default=10.0, help="with --shoot: seconds before it")
    parser.add_argument("--twin", help="with --shoot: the twin to select")
    parser.add_argument("--chromium", default=os.environ.get("ARMTWIN_CHROMIUM") or shutil.which("chromium"),
                        help="the browser to drive (default: $ARMTWIN_CHROMIUM, else chromium on the PATH)")
    args = parser.parse_args()
    if args.chromium is None:
        print("SKIPPED: Chromium is not installed (scripts/install-deps.sh installs it)")
        return SKIP
    try:
        import websocket  # python3-websocket
    except ImportError:
        print("SKIPPED: python3-websocket is not installed (scripts/install-deps.sh installs it)")
        return SKIP

    os.makedirs(args.out, exist_ok=True)
    if args.shoot:
        return shoot(websocket, args)
    started = []

    def start(name, argv):
        p = procs.start(argv, os.path.join(args.out, name + ".log"))
        started.append(p)
        return p

    browser = None
    domain = str(args.domain)
    try:
        ids = [f"arm{k}" for k in range(args.twins)]
        for twin in ids:
            start("twin_" + twin, [os.path.join(args.bin, "twin_service"), "--twin", twin, "--domain", domain,
                                   "--mode", "realtime"])
        port = free_port()
        view = start("twin_view", [os.path.join(args.bin, "twin_view"), "--domain", domain, "--port", str(port)])
        base = f"http://127.0.0.1:{port}"
        listed = lambda: len(http_json(base + "/api/twins")["twins"]) == len(ids)
        wait_for(f"twin_view to list {len(ids)} twins", lambda: _quiet(listed), timeout=60)

        browser = Browser(websocket, args.out, args.chromium)
        browser.call("Page.enable")
        browser.call("Page.navigate", url=base + "/")

        def step_shown():
            text = browser.eval("document.getElementById('step') && document.getElementById('step').textContent")
            return int(text) if text and text.strip().isdigit() else None

        # Every twin listed, the first selected, its step advancing.
        wait_for("every twin in the page's list",
                 lambda: browser.eval("document.querySelectorAll('#twins [data-twin]').length") == len(ids))
        first = wait_for("a step shown", step_shown)
        wait_for("the step shown to advance", lambda: (step_shown() or 0) > first + 50)
        assert browser.eval("document.getElementById('selected').textContent") == "arm0"

        # The first view frames the whole arm: at rest it hangs below its
        # base, and every joint shows, well inside the view, the arm a good
        # part of its height (the old camera looked down at the base's disc).
        def arm_in_view():
            text = browser.eval("document.getElementById('view').dataset.armNdc || ''")
            points = json.loads(text) if text else []
            return points if len(points) == 4 else None
        points = wait_for("the arm's joints drawn", arm_in_view)
        print(f"the arm at rest in the first view (x, y in -1..1): {points}")
        assert all(abs(x) <= 0.9 and abs(y) <= 0.9 for x, y in points), f"a joint outside the view: {points}"
        ys = [y for _, y in points]
        assert max(ys) - min(ys) >= 0.3, f"the arm fills too little of the view: {points}"
        assert ys[3] < ys[0], f"the tip does not hang below the base: {points}"

        # The page's rates at 100 Hz states, and twin_view's CPU meanwhile.
        counters = "[window.armtwinView.statesReceived, window.armtwinView.framesDrawn]"
        states0, frames0 = browser.eval(counters)
        cpu0, t0 = cpu_seconds(view.pid), time.monotonic()
        time.sleep(5.0)
        states1, frames1 = browser.eval(counters)
        cpu1, t1 = cpu_seconds(view.pid), time.monotonic()
        dt = t1 - t0
        print(f"page at 100 Hz states: {(states1 - states0) / dt:.1f} states/s received, "
              f"{(frames1 - frames0) / dt:.1f} frames/s drawn; twin_view CPU {100 * (cpu1 - cpu0) / dt:.1f} % "
              f"of a core ({len(ids)} twins in the domain, one page)")
        assert states1 > states0 and frames1 > frames0, "the page stopped drawing"

        # Switching: another twin's states.
        other = ids[-1]
        browser.eval(f"document.querySelector('#twins [data-twin=\"{other}\"]').click()")
        wait_for(f"{other} selected", lambda: browser.eval("document.getElementById('selected').textContent") == other)
        switched = wait_for(f"a step of {other}", step_shown)
        wait_for(f"{other}'s step to advance", lambda: (step_shown() or 0) > switched + 20)
        browser.eval("document.querySelector('#twins [data-twin=\"arm0\"]').click()")
        wait_for("arm0 selected again", lambda: browser.eval("document.getElementById('selected').textContent") == "arm0")

        def fill(values, duration="3", ident="browser-1"):
            browser.eval(f"""(() => {{
                const set = (id, v) => {{ const e = document.getElementById(id); e.value = v;
                    e.dispatchEvent(new Event('input', {{bubbles: true}}));
                    e.dispatchEvent(new Event('change', {{bubbles: true}})); }};
                set('d-kind', 'ee_wrench'); set('d-timing', 'now'); set('d-values', {json.dumps(values)});
                set('d-duration', {json.dumps(duration)}); set('d-id', {json.dumps(ident)});
                document.getElementById('d-submit').click(); }})()""")

        def twin_status():
            out = subprocess.run([os.path.join(args.bin, "twinctl"), "wait", "--twin", "arm0", "--domain", domain,
                                  "--timeout", "10"], capture_output=True, text=True, timeout=60)
            assert out.returncode == 0, out.stderr
            return out.stdout

        # Bad input is refused by the service with the twin's own rules, its
        # reason shown as is and naming the field; nothing reaches the twin.
        # The page states no rule of its own.
        def refused_with(field, before):
            wait_for(f"the service's refusal naming {field}", lambda: browser.eval(
                "window.armtwinView.refused") > before and field in browser.eval(
                "document.getElementById('d-message').textContent"))

        for bad, field in [("abc", "values[0]"), ("1,,2,0,0,0", "values[1]"), ("0,0,NaN,0,0,0", "values[2]"),
                           ("1,2,3", "values"), ("0,0,-900,0,0,0", "values[2]")]:
            before = browser.eval("window.armtwinView.refused")
            fill(bad)
            refused_with(field, before)
        before = browser.eval("window.armtwinView.refused")
        fill("0,0,-1,0,0,0", duration="0")
        refused_with("duration", before)
        status = twin_status()
        assert "(0 accepted, 0 rejected)" in status, f"refused input reached the twin: {status}"

        # A disturbance from the form reaches the twin.
        fill("0,0,-1,0,0,0", duration="5", ident="browser-1")
        wait_for("the page to see the twin acknowledge it", lambda: "acknowledged" in browser.eval(
            "document.getElementById('d-message').textContent"), timeout=30)
        status = twin_status()
        assert "last disturbance 'browser-1'" in status and "1 accepted" in status, status
        wait_for("the wrench in the page's disturbance list", lambda: browser.eval(
            "document.getElementById('disturbances').textContent.includes('browser-1')"))

        time.sleep(1.0)
        shot = browser.call("Page.captureScreenshot", format="png")
        path = os.path.join(args.out, "twin_view.png")
        with open(path, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        print(f"screenshot: {path}")
        print("twin_view in the browser: every check passed")
        return 0
    finally:
        if browser is not None:
            browser.close()
        procs.stop(started)


def shoot(websocket, args):
    browser = Browser(websocket, args.out, args.chromium)
    try:
        browser.call("Page.enable")
        browser.call("Page.navigate", url=args.shoot)
        if args.twin:
            wait_for(f"{args.twin} in the list", lambda: browser.eval(
                f"document.querySelector('#twins [data-twin=\"{args.twin}\"]') !== null"))
            browser.eval(f"document.querySelector('#twins [data-twin=\"{args.twin}\"]').click()")
        time.sleep(args.wait)
        path = os.path.join(args.out, "twin_view.png")
        with open(path, "wb") as f:
            f.write(base64.b64decode(browser.call("Page.captureScreenshot", format="png")["data"]))
        print(f"screenshot: {path}")
        return 0
    finally:
        browser.close()


def _quiet(check):
    try:
        return check()
    except OSError:
        return False


if __name__ == "__main__":
    sys.exit(main())
