"""Check the report page in headless Chromium: no console errors, offline, images, non-blank.

check_page(page) starts /usr/bin/chromium headless with a fresh profile, speaks the
DevTools protocol over a small standard-library WebSocket client and returns what
is wrong; postprocess/check_report.py is its command line. The checks: docs/report.md.
"""
import base64
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars"]
WIDTH, HEIGHT = 1400, 2000
MIN_NONWHITE = 0.02       # at least 2 % of the screenshot's pixels are not white
MIN_COLOURS = 16          # and it has at least 16 distinct colours
IMAGE_PROBE = """(() => { const imgs = Array.from(document.images);
  return JSON.stringify({count: imgs.length,
    not_data: imgs.filter(i => !i.src.startsWith('data:')).map(i => i.src.slice(0, 80)),
    broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt),
    sections: Array.from(document.querySelectorAll('section h2')).map(h => h.textContent),
    height: document.documentElement.scrollHeight}); })()"""


class ChromiumError(RuntimeError):
    """Chromium could not be started or did not answer."""


# --- a minimal WebSocket client (RFC 6455, text frames, client side) -------------------------

class WebSocket:
    """Just enough of RFC 6455 for the DevTools protocol: masked text frames out,
    (possibly fragmented) text frames in, pings answered, close detected."""

    def __init__(self, url, timeout):
        m = re.fullmatch(r"ws://([^/:]+):(\d+)(/.*)", url)
        if not m:
            raise ChromiumError(f"not a ws:// URL: {url}")
        host, port, path = m.group(1), int(m.group(2)), m.group(3)
        self.sock = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self._fill()
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ChromiumError(f"WebSocket handshake failed: {head[:80]!r}")

    def _fill(self):
        chunk = self.sock.recv(1 << 16)
        if not chunk:
            raise ChromiumError("WebSocket closed by Chromium")
        self.buf += chunk

    def pending(self, wait):
        """True if a frame can be read within `wait` seconds."""
        import select
        return bool(self.buf) or bool(select.select([self.sock], [], [], wait)[0])

    def _send_frame(self, opcode, payload):
        head = bytes([0x80 | opcode])
        n = len(payload)
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + body)

    def send(self, text):
        self._send_frame(0x1, text.encode())

    def _read(self, n):
        while len(self.buf) < n:
            self._fill()
        data, self.buf = self.buf[:n], self.buf[n:]
        return data

    def recv(self):
        parts = []
        while True:
            b0, b1 = self._read(2)
            opcode, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            if opcode == 0x8:
                raise ChromiumError("WebSocket closed by Chromium")
            if opcode == 0x9:
                self._send_frame(0xA, payload)
                continue
            if opcode in (0x1, 0x0):
                parts.append(payload)
                if b0 & 0x80:
                    return b"".join(parts).decode()

    def close(self):
        try:
            self._send_frame(0x8, b"")
        except OSError:
            pass
        self.sock.close()


class DevTools:
    """Commands and events of one page target."""

    def __init__(self, ws):
        self.ws = ws
        self.next_id = 0
        self.events = []

    def call(self, method, **params):
        self.next_id += 1
        mid = self.next_id
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == mid:
                if "error" in msg:
                    raise ChromiumError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def wait_event(self, method, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(e["method"] == method for e in self.events):
                return True
            msg = json.loads(self.ws.recv())
            if "method" in msg:
                self.events.append(msg)
        return False

    def drain(self, seconds):
        """Collect events for `seconds` more (late console messages)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if not self.ws.pending(0.1):
                continue
            msg = json.loads(self.ws.recv())
            if "method" in msg:
                self.events.append(msg)


# --- Chromium --------------------------------------------------------------------------------

def start_chromium(profile, timeout):
    """(process, DevTools websocket URL of the first page)."""
    if not Path(CHROMIUM).exists():
        raise ChromiumError(f"{CHROMIUM} not found (Debian package: chromium)")
    proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                             "--remote-debugging-port=0", f"--window-size={WIDTH},{HEIGHT}",
                             "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    end = time.monotonic() + timeout
    port = None
    while time.monotonic() < end and port is None:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            raise ChromiumError(f"chromium exited with status {proc.returncode}")
        m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
        if m:
            port = int(m.group(1))
    if port is None:
        proc.kill()
        raise ChromiumError("chromium did not report its DevTools port")
    while time.monotonic() < end:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if pages:
                return proc, pages[0]["webSocketDebuggerUrl"]
        except OSError:
            pass
        time.sleep(0.2)
    proc.kill()
    raise ChromiumError("no page target in chromium")


def stop(proc):
    """End the Chromium we started (its process group leader only, by pid)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


# --- what is checked -------------------------------------------------------------------------

def problems_from_events(events):
    """Console errors/warnings, exceptions, error log entries, non-local requests."""
    out = []
    for e in events:
        m, p = e["method"], e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "warning", "assert"):
            text = " ".join(str(a.get("value", a.get("description", "")))
                            for a in p.get("args", []))
            out.append(f"console.{p['type']}: {text}")
        elif m == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            out.append(f"Uncaught exception: {d.get('text')} "
                       f"{d.get('exception', {}).get('description', '')}".strip())
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") in ("error", "warning"):
            en = p["entry"]
            out.append(f"log {en['level']} ({en.get('source')}): {en.get('text')} "
                       f"{en.get('url', '')}")
        elif m == "Network.requestWillBeSent":
            url = p.get("request", {}).get("url", "")
            if not url.startswith(("file:", "data:", "about:")):
                out.append(f"external request: {url[:120]}")
        elif m == "Network.loadingFailed":
            out.append(f"failed to load: {p.get('errorText')}")
    return out


def screenshot_stats(png_bytes):
    """(fraction of non-white pixels, number of distinct colours) of a PNG."""
    import io
    from PIL import Image
    with Image.open(io.BytesIO(png_bytes)) as im:
        rgb = im.convert("RGB")
        px = list(rgb.getdata())
    nonwhite = sum(1 for r, g, b in px if min(r, g, b) < 245) / max(1, len(px))
    colours = len(set(px))
    return nonwhite, colours, rgb.size


def check_page(page, screenshot=None, timeout=60):
    """Load `page` in headless Chromium; returns a dict with 'ok' and 'problems'."""
    page = Path(page).resolve()
    if not page.is_file():
        return {"ok": False, "problems": [f"no page {page}"]}
    profile = tempfile.mkdtemp(prefix="report-check-chromium-")
    proc = None
    try:
        proc, ws_url = start_chromium(profile, timeout)
        ws = WebSocket(ws_url, timeout)
        dt = DevTools(ws)
        for domain in ("Page", "Runtime", "Log", "Network"):
            dt.call(f"{domain}.enable")
        dt.call("Emulation.setDeviceMetricsOverride", width=WIDTH, height=HEIGHT,
                deviceScaleFactor=1, mobile=False)
        dt.call("Page.navigate", url=page.as_uri())
        loaded = dt.wait_event("Page.loadEventFired", timeout)
        dt.drain(1.0)
        probe = json.loads(dt.call("Runtime.evaluate", expression=IMAGE_PROBE,
                                   returnByValue=True)["result"]["value"])
        shot = base64.b64decode(dt.call("Page.captureScreenshot", format="png")["data"])
        ws.close()
    finally:
        if proc is not None:
            stop(proc)
        shutil.rmtree(profile, ignore_errors=True)
    problems = problems_from_events(dt.events)
    if not loaded:
        problems.append("the page did not finish loading")
    if probe["count"] == 0:
        problems.append("the page has no images")
    problems += [f"img src is not a data: URI: {s}" for s in probe["not_data"]]
    problems += [f"img did not decode: {alt}" for alt in probe["broken"]]
    nonwhite, colours, size = screenshot_stats(shot)
    if nonwhite < MIN_NONWHITE or colours < MIN_COLOURS:
        problems.append(f"screenshot looks blank: {100 * nonwhite:.1f} % non-white pixels, "
                        f"{colours} colours")
    if screenshot:
        screenshot = Path(screenshot)
        tmp = screenshot.with_name(f".{screenshot.name}.tmp-{os.getpid()}")
        tmp.write_bytes(shot)
        os.replace(tmp, screenshot)
    return {"ok": not problems, "problems": problems, "images": probe["count"],
            "sections": probe["sections"], "page_height_px": probe["height"],
            "screenshot_nonwhite": nonwhite, "screenshot_colours": colours,
            "screenshot_size": size, "events": len(dt.events)}
