"""Headless Chromium driven over the DevTools protocol on a pipe, with the standard library only.

``Browser`` starts ``chromium --headless --remote-debugging-pipe`` (commands on its fd 3,
answers on fd 4, NUL-terminated JSON), opens one page and loads a URL; ``load`` returns what a
reader's browser did with it: every console message and uncaught exception, every failed
request, every request that left the machine, the images with their natural widths, and a
full-page PNG screenshot. No network: the browser's background services are switched off.

Also a script (the screenshot of the report's top in ``docs/``)::

    python tests/crossval/cdp_browser.py report/index.html docs/report-top.png [--height 900]
"""
from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
         "--remote-debugging-pipe"]
# a hang guard, not a speed limit: a command chromium does not answer in this long is a hang
ANSWER_SECONDS = 180.0


class BrowserUnavailable(RuntimeError):
    """Chromium is not installed or does not start here (the reason is the message)."""


def executable() -> str | None:
    return next((p for p in map(shutil.which, NAMES) if p), None)


class Browser:
    """One headless Chromium with one page; a context manager."""

    def __init__(self, width: int = 1300, height: int = 900):
        exe = executable()
        if exe is None:
            raise BrowserUnavailable(f"no Chromium on PATH (looked for {', '.join(NAMES)}; "
                                     "Debian: apt-get install chromium)")
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="nfa-chromium-")
        cmd_r, self._cmd_w = os.pipe()
        self._ans_r, ans_w = os.pipe()
        # the child's ends move above 4, then become its fds 3 (commands) and 4 (answers)
        high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 5) for fd in (cmd_r, ans_w)]
        os.close(cmd_r)
        os.close(ans_w)
        self._log = tempfile.TemporaryFile()
        trampoline = ("import os, sys; os.dup2(int(sys.argv[1]), 3); os.dup2(int(sys.argv[2]), 4); "
                      "os.close(int(sys.argv[1])); os.close(int(sys.argv[2])); os.execv(sys.argv[3], sys.argv[3:])")
        self._proc = subprocess.Popen([sys.executable, "-c", trampoline, *map(str, high), exe, *FLAGS,
                                       f"--user-data-dir={self._profile}", f"--window-size={width},{height}",
                                       "about:blank"],
                                      pass_fds=high, stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log)
        for fd in high:
            os.close(fd)
        self._buf, self._id, self.events, self.session = b"", 0, [], None
        try:
            self.version = self.send("Browser.getVersion")["product"]
        except BrowserUnavailable:
            self.close()
            raise

    # -- the protocol --------------------------------------------------------------------------
    def send(self, method: str, session: str | None = None, **params) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        while True:
            m = self._read()
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_for(self, method: str) -> dict:
        for i, m in enumerate(self.events):
            if m.get("method") == method:
                return self.events.pop(i)
        while True:
            m = self._read()
            if m.get("method") == method:
                return m
            self.events.append(m)

    def _read(self) -> dict:
        while b"\0" not in self._buf:
            ready, _, _ = select.select([self._ans_r], [], [], ANSWER_SECONDS)
            chunk = os.read(self._ans_r, 1 << 20) if ready else b""
            if not chunk:
                raise BrowserUnavailable(f"Chromium {'closed its pipe' if ready else 'did not answer'}: "
                                         + self._stderr_tail())
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def _stderr_tail(self) -> str:
        self._log.seek(0)
        lines = [ln for ln in self._log.read().decode(errors="replace").splitlines() if "dbus" not in ln]
        return " | ".join(lines[-3:]) or "no output"

    # -- a page ----------------------------------------------------------------------------------
    def load(self, url: str) -> dict:
        """Load ``url`` in a new page; the page's record (module docstring)."""
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        s = self.session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.send(f"{domain}.enable", s)
        self.events.clear()
        self.send("Page.navigate", s, url=url)
        self.wait_for("Page.loadEventFired")
        page = self.send("Runtime.evaluate", s, returnByValue=True, expression="""JSON.stringify({
            images: [...document.images].map(i => ({src: i.getAttribute('src'), complete: i.complete,
                                                    naturalWidth: i.naturalWidth, width: i.width, height: i.height})),
            links: [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href')),
            ids: [...document.querySelectorAll('[id]')].map(e => e.id),
            height: document.documentElement.scrollHeight, width: document.documentElement.scrollWidth})""")
        record = json.loads(page["result"]["value"])
        m = self.events
        record["console"] = [
            f"{e['params']['type']}: " + " ".join(str(a.get("value", a.get("description", ""))) for a in e["params"]["args"])
            for e in m if e.get("method") == "Runtime.consoleAPICalled"]
        record["errors"] = ([e["params"]["exceptionDetails"].get("text", "exception") for e in m
                             if e.get("method") == "Runtime.exceptionThrown"]
                            + [f"{e['params']['entry']['level']}: {e['params']['entry']['text']}" for e in m
                               if e.get("method") == "Log.entryAdded" and e["params"]["entry"]["level"] == "error"]
                            + [c for c in record["console"] if c.startswith(("error", "assert"))]
                            + [f"request failed: {e['params'].get('errorText')}" for e in m
                               if e.get("method") == "Network.loadingFailed"])
        record["requests"] = [e["params"]["request"]["url"] for e in m if e.get("method") == "Network.requestWillBeSent"]
        record["screenshot"] = self.screenshot(record["height"])
        return record

    def screenshot(self, height: int) -> bytes:
        """PNG of the page's top ``height`` CSS pixels (the full page when ``height`` is its
        scroll height), at the browser's width and scale 1."""
        s = self.session
        self.send("Emulation.setDeviceMetricsOverride", s, width=self.width, height=int(height),
                  deviceScaleFactor=1, mobile=False)
        shot = self.send("Page.captureScreenshot", s, format="png", captureBeyondViewport=True,
                         clip={"x": 0, "y": 0, "width": self.width, "height": int(height), "scale": 1})
        return base64.b64decode(shot["data"])

    def close(self) -> None:
        if self._proc.poll() is None:
            try:
                os.write(self._cmd_w, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
                self._proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                self._proc.kill()
                self._proc.wait()
        for fd in (self._cmd_w, self._ans_r):
            try:
                os.close(fd)
            except OSError:
                pass
        self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="Screenshot of the top of a page (headless Chromium).")
    ap.add_argument("page", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--height", type=int, default=900, help="CSS pixels from the top (default 900)")
    ap.add_argument("--width", type=int, default=1300)
    args = ap.parse_args(argv)
    with Browser(width=args.width, height=args.height) as b:
        rec = b.load(args.page.resolve().as_uri())
        if rec["errors"]:
            print("\n".join(rec["errors"]), file=sys.stderr)
            return 1
        args.png.write_bytes(b.screenshot(min(args.height, rec["height"])))
    print(f"wrote {args.png} ({args.width} x {min(args.height, rec['height'])} px, {b.version})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
