"""A small headless-Chromium driver for the viewer's tests: the DevTools protocol over a
websocket (``websocket-client``), one page per :meth:`Chromium.open`, every JavaScript
exception, console error and log error of the page collected.

Chromium is Debian's ``chromium`` package (``scripts/test.sh`` installs it); WebGL runs on
SwiftShader, Chromium's CPU renderer, so no GPU or display is needed.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from typing import Any, Dict, List, Optional

import websocket  # websocket-client

__all__ = ["Chromium", "find_chromium"]


def find_chromium() -> Optional[str]:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Page:
    """One tab, attached through a flat DevTools session."""

    def __init__(self, browser: "Chromium", session: str):
        self.browser, self.session = browser, session
        self.errors: List[str] = []
        #: The URL of every request the page made (the page itself included).
        self.requests: List[str] = []

    def send(self, method: str, params: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
        return self.browser._call(method, params or {}, self.session)

    def evaluate(self, expression: str) -> Any:
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in r:
            raise AssertionError(f"page: {expression!r} threw: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 20.0) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            v = self.evaluate(expression)
            if v:
                return v
            if self.errors:
                raise AssertionError(f"page errors while waiting for {expression!r}: {self.errors}")
            time.sleep(0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {expression!r}; errors: {self.errors}")

    def screenshot(self) -> bytes:
        return base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])


class Chromium:
    """A headless Chromium; ``with Chromium() as c: page = c.open(url)``."""

    def __init__(self, executable: str, width: int = 1280, height: int = 800):
        self.profile = tempfile.mkdtemp(prefix="closedchain-chromium-")
        args = [
            executable,
            "--headless=new",
            "--remote-debugging-port=0",
            f"--user-data-dir={self.profile}",
            f"--window-size={width},{height}",
            "--no-first-run",
            "--no-default-browser-check",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-extensions",
            "--disable-background-networking",
            "about:blank",
        ]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            args.insert(1, "--no-sandbox")  # Chromium refuses to run as root with its sandbox
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        url = None
        end = time.monotonic() + 30.0
        lines = []
        assert self.proc.stderr is not None
        while time.monotonic() < end:
            line = self.proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            m = re.search(r"DevTools listening on (ws://\S+)", line)
            if m:
                url = m.group(1)
                break
        if url is None:
            self.close()
            raise RuntimeError("chromium did not start: " + "".join(lines[-20:]))
        self.ws = websocket.create_connection(url, timeout=30, suppress_origin=True)
        self._id = 0
        self.pages: Dict[str, Page] = {}

    def _call(self, method: str, params: Dict[str, Any], session: Optional[str] = None) -> Dict[str, Any]:
        self._id += 1
        msg: Dict[str, Any] = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        self.ws.send(json.dumps(msg))
        while True:
            r = json.loads(self.ws.recv())
            if r.get("id") == self._id:
                if "error" in r:
                    raise RuntimeError(f"{method}: {r['error']}")
                return r.get("result", {})
            self._event(r)

    def _event(self, r: Dict[str, Any]) -> None:
        page = self.pages.get(r.get("sessionId", ""))
        if page is None:
            return
        method, p = r.get("method"), r.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            page.errors.append(f"exception: {d.get('exception', {}).get('description') or d.get('text')}")
        elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            page.errors.append("console.error: " + " ".join(str(a.get("value", a.get("description"))) for a in p.get("args", [])))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            page.errors.append("log: " + p["entry"].get("text", ""))
        elif method == "Network.requestWillBeSent":
            page.requests.append(p.get("request", {}).get("url", ""))

    def open(self, url: str) -> Page:
        """A new tab at ``url``, its errors collected from the start."""
        target = self._call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self._call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session)
        self.pages[session] = page
        for domain in ("Runtime", "Log", "Page", "Network"):
            page.send(f"{domain}.enable")
        page.send("Page.navigate", {"url": url})
        return page

    def close(self) -> None:
        try:
            if getattr(self, "ws", None) is not None:
                self.ws.close()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> "Chromium":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
