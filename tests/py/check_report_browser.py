#!/usr/bin/env python3
"""The report page in a real browser: headless Chromium driven over the DevTools protocol.

Usage: python check_report_browser.py --bin MOCAP_LABEL --out DIR

Labels the committed sample trial, writes its report, opens it in headless Chromium
(Debian's `chromium`, listening on 127.0.0.1 only) and checks, as a person would use it:
the 3D canvas draws the markers; a mouse click on the frame slider moves the frame (the
timeline cursor follows); Play advances frames; a click on a review item selects its
piece, typing a label into the focused label list and clicking Apply records the
correction, and clicking Download saves the corrections file; `relabel` applies that
file (the piece gets the label, the sidecar marks it manual). Last, a trial whose label
is markup (`<img onerror=...>`) is reported and opened: no element or script of it may
run. Screenshots go to DIR. Exits 1 on any failure; prints 'N passed, N failed'.
"""
import argparse
import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import websocket

REPO = Path(__file__).resolve().parent.parent.parent
RESULTS = []


def check(name, ok, detail=""):
    RESULTS.append(ok)
    print(("ok      " if ok else "FAILED  ") + name + (f": {detail}" if detail else ""))


class Browser:
    """One headless Chromium and one page, spoken to over the DevTools protocol."""

    def __init__(self, exe, profile):
        self.proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
             f"--user-data-dir={profile}", "--window-size=1100,1500", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        url, deadline = None, time.time() + 30
        while time.time() < deadline and url is None:
            line = self.proc.stderr.readline()
            m = re.search(r"DevTools listening on (ws://\S+)", line or "")
            if m:
                url = m.group(1)
        if url is None:
            raise RuntimeError("chromium did not start its DevTools endpoint")
        self.id, self.events = 0, []
        self.browser = websocket.create_connection(url, timeout=30)
        target = self.call_on(self.browser, "Target.createTarget", url="about:blank")["targetId"]
        port = re.search(r":(\d+)/", url).group(1)
        self.page = websocket.create_connection(f"ws://127.0.0.1:{port}/devtools/page/{target}", timeout=30)
        for m in ("Page.enable", "Runtime.enable"):
            self.call(m)

    def call_on(self, ws, method, **params):
        self.id += 1
        ws.send(json.dumps({"id": self.id, "method": method, "params": params}))
        while True:
            msg = json.loads(ws.recv())
            if msg.get("id") == self.id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def call(self, method, **params):
        return self.call_on(self.page, method, **params)

    def eval(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expr}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_event(self, method, timeout=20):
        deadline = time.time() + timeout
        while time.time() < deadline:
            for e in self.events:
                if e.get("method") == method:
                    self.events.remove(e)
                    return e
            self.page.settimeout(max(0.1, deadline - time.time()))
            try:
                self.events.append(json.loads(self.page.recv()))
            except websocket.WebSocketTimeoutException:
                break
        return None

    def open(self, path):
        self.call("Page.navigate", url=path.resolve().as_uri())
        return self.wait_event("Page.loadEventFired") is not None

    def click(self, x, y):
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)

    def click_element(self, selector):
        """Scrolls the element into view and clicks its centre with the mouse."""
        r = self.eval(f"(() => {{ const e = document.querySelector({json.dumps(selector)});"
                      "e.scrollIntoView({block: 'center'}); const b = e.getBoundingClientRect();"
                      "return [b.left + b.width / 2, b.top + b.height / 2, b.width, b.height]; })()")
        self.click(r[0], r[1])
        return r

    def type_text(self, text):
        for ch in text:
            self.call("Input.dispatchKeyEvent", type="keyDown", text=ch, key=ch)
            self.call("Input.dispatchKeyEvent", type="keyUp", key=ch)

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", format="png", captureBeyondViewport=False)["data"]
        Path(path).write_bytes(base64.b64decode(data))

    def errors(self):
        return [e for e in self.events if e.get("method") == "Runtime.exceptionThrown"]

    def close(self):
        try:
            self.call_on(self.browser, "Browser.close")
        except Exception:  # noqa: BLE001
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}: {r.stderr.strip()[-400:]}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        print("SKIP: chromium not installed (apt-get install chromium)")
        print("0 passed, 0 failed")
        return 0
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    binary = str(Path(args.bin).resolve())
    labelled = out / "walk.labelled.c3d"
    run([binary, "label", str(REPO / "data/samples/nexgen-walk.c3d"), "-o", str(labelled)])
    page = out / "walk.html"
    run([binary, "report", str(labelled), "-o", str(page)])
    downloads = out / "downloads"
    shutil.rmtree(downloads, ignore_errors=True)
    downloads.mkdir()
    with tempfile.TemporaryDirectory() as profile:
        b = Browser(exe, profile)
        try:
            b.call_on(b.browser, "Browser.setDownloadBehavior", behavior="allow", downloadPath=str(downloads))
            check("the page loads", b.open(page))
            frames = b.eval("document.getElementById('frame').max|0") + 1
            drawn = b.eval("(() => { const c = document.getElementById('view');"
                           "const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
                           "let n = 0; for (let i = 0; i < d.length; i += 4)"
                           " if (d[i] !== 251 || d[i+1] !== 251 || d[i+2] !== 251) n++; return n; })()")
            markers = b.eval("window.mocapViewer.state.drawn")
            check("the 3D canvas draws the markers", drawn > 1500 and markers == 40,
                  f"{markers} markers, {drawn} pixels drawn")
            b.screenshot(out / "report-frame0.png")
            x0 = b.eval("+document.getElementById('cursor').getAttribute('x1')")
            rect = b.eval("(() => { const e = document.getElementById('frame'); e.scrollIntoView({block: 'center'});"
                          "const r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()")
            b.click(rect[0] + rect[2] * 0.75, rect[1] + rect[3] / 2)
            f = b.eval("window.mocapViewer.state.frame")
            x1 = b.eval("+document.getElementById('cursor').getAttribute('x1')")
            text = b.eval("document.getElementById('frame-text').textContent")
            check("a click on the slider moves the frame", abs(f - 0.75 * (frames - 1)) < 0.06 * frames,
                  f"frame {f} of {frames}; {text}")
            check("the timeline cursor follows the frame", x1 > x0 + 100, f"cursor x {x0:.0f} -> {x1:.0f}")
            b.click_element("#play")
            time.sleep(0.6)
            b.click_element("#play")
            f2 = b.eval("window.mocapViewer.state.frame")
            check("Play advances the frame", f2 != f, f"frame {f} -> {f2}")
            # A correction through the page's own controls.
            item = b.eval("document.querySelector('#review button').textContent")
            b.click_element("#review button")
            sel = b.eval("window.mocapViewer.state.sel")
            check("a review item selects its piece", sel is not None, f"{item} -> {sel}")
            b.eval("document.getElementById('fix-label').focus()")
            b.type_text("RBAK")
            chosen = b.eval("document.getElementById('fix-label').value")
            check("typing picks a label in the list", chosen == "RBAK", f"chose {chosen!r}")
            b.click_element("#fix-apply")
            shown = json.loads(b.eval("document.getElementById('fixes-json').value") or "{}")
            fixes = shown.get("corrections", [])
            check("Apply records the correction", len(fixes) == 1 and fixes[0]["to"] == "RBAK", json.dumps(fixes))
            b.screenshot(out / "report-corrected.png")
            b.click_element("#fix-download")
            saved = downloads / "walk.labelled.fixes.json"
            deadline = time.time() + 15
            while time.time() < deadline and not saved.exists():
                time.sleep(0.2)
            time.sleep(0.3)
            got = json.loads(saved.read_text()) if saved.exists() else None
            check("Download saves the corrections file", got == shown, str(saved))
            check("no script error in the page", not b.errors(), str(b.errors()[:1]))
            if got:
                fixed = out / "walk.fixed.c3d"
                run([binary, "relabel", str(labelled), str(saved), "-o", str(fixed)])
                info = json.loads(run([binary, "info", "--json", str(fixed)]))
                side = json.loads((out / "walk.fixed.json").read_text())
                c = fixes[0]
                rbak = [r for r in side["points"] if r["label"] == "RBAK"]
                manual = rbak and any(p["manual"] and p["first"] == c["first"] and p["last"] == c["last"]
                                      for p in rbak[0]["pieces"])
                check("relabel applies the downloaded corrections", "RBAK" in info["labels"] and bool(manual),
                      f"RBAK piece {rbak[0]['pieces'] if rbak else None}")
                # Markup in a label stays text.
                hostile = {"format": "mocap-label-fixes/1", "trial": "", "frames": 0, "corrections": [
                    {"point": c["point"], "first": c["first"], "last": c["last"], "from": c["from"],
                     "to": "<img src=x onerror=\"window.__pwned=1\">"}]}
                hfile = out / "hostile.fixes.json"
                hfile.write_text(json.dumps(hostile))
                htrial = out / "hostile.c3d"
                run([binary, "relabel", str(labelled), str(hfile), "-o", str(htrial)])
                hpage = out / "hostile.html"
                run([binary, "report", str(htrial), "-o", str(hpage)])
                b.open(hpage)
                time.sleep(0.3)
                pwned = b.eval("window.__pwned === 1 || document.querySelectorAll('img').length > 0")
                shown_text = b.eval("document.body.innerText.includes('<img src=x')")
                check("a label that is markup is shown as text, never run", not pwned and shown_text,
                      f"ran: {pwned}, shown as text: {shown_text}")
        finally:
            b.close()
    print(f"screenshots in {out}")
    passed, failed = sum(RESULTS), len(RESULTS) - sum(RESULTS)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
