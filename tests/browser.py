"""Helper: open a page in headless Chromium through the DevTools protocol and return its screenshot and the
JavaScript errors it raised (uncaught exceptions, console.error, error log entries)."""
import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def load(path, width: int = 1280, height: int = 900, settle_s: float = 2.0, timeout_s: float = 60.0):
    """(PNG bytes, [error messages]) of the page ``path`` as Chromium renders it."""
    import websocket

    profile = tempfile.mkdtemp(prefix="uci_chromium_")
    proc = subprocess.Popen([chromium(), "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                             "--enable-unsafe-swiftshader", f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             "--remote-allow-origins=http://127.0.0.1",
                             f"--window-size={width},{height}", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file, end = os.path.join(profile, "DevToolsActivePort"), time.time() + timeout_s
        while not os.path.exists(port_file) or not open(port_file).read().strip():
            if time.time() > end or proc.poll() is not None:
                raise RuntimeError("Chromium did not start its DevTools endpoint")
            time.sleep(0.1)
        port = open(port_file).read().split()[0]
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10))
        ws = websocket.create_connection(next(t for t in targets if t["type"] == "page")["webSocketDebuggerUrl"],
                                         timeout=timeout_s, origin="http://127.0.0.1")
        ids, errors, loaded = iter(range(1, 10**6)), [], False

        def send(method, **params):
            k = next(ids)
            ws.send(json.dumps({"id": k, "method": method, "params": params}))
            return k

        def pump(until_id=None, until_s=None):
            nonlocal loaded
            stop = time.time() + (until_s if until_s is not None else timeout_s)
            while time.time() < stop:
                ws.settimeout(max(0.05, stop - time.time()))
                try:
                    msg = json.loads(ws.recv())
                except websocket.WebSocketTimeoutException:
                    break
                m = msg.get("method")
                if m == "Runtime.exceptionThrown":
                    d = msg["params"]["exceptionDetails"]
                    errors.append(d.get("exception", {}).get("description") or d.get("text", "exception"))
                elif m == "Runtime.consoleAPICalled" and msg["params"]["type"] in ("error", "assert"):
                    errors.append(" ".join(str(a.get("value", a.get("description", ""))) for a in msg["params"]["args"]))
                elif m == "Log.entryAdded" and msg["params"]["entry"]["level"] == "error":
                    errors.append(msg["params"]["entry"]["text"])
                elif m == "Page.loadEventFired":
                    loaded = True
                if until_id is not None and msg.get("id") == until_id:
                    return msg
            return None

        for method in ("Runtime.enable", "Log.enable", "Page.enable"):
            pump(send(method))
        pump(send("Page.navigate", url="file://" + os.path.abspath(path)))
        end = time.time() + timeout_s
        while not loaded and time.time() < end:
            pump(until_s=0.5)
        if not loaded:
            raise RuntimeError(f"{path}: the page did not finish loading in {timeout_s:g} s")
        pump(until_s=settle_s)  # plotly draws after the load event
        shot = pump(send("Page.captureScreenshot", format="png"))
        ws.close()
        return base64.b64decode(shot["result"]["data"]), errors
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(profile, ignore_errors=True)
