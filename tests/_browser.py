"""Headless Chromium for the tests that open pages (tests/test_site.py; tests/test_gallery_page.py does the
same): Debian's chromium, installed by scripts/install-chromium where missing (Playwright cannot download its
own browsers here), driven by Playwright through ``executable_path``; and a local HTTP server for a folder."""

from __future__ import annotations

import contextlib
import functools
import http.server
import subprocess
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "scripts" / "install-chromium"
# --no-sandbox: root in a container; --disable-dev-shm-usage: a container's /dev/shm is often 64 MB
LAUNCH_ARGS = ["--no-sandbox", "--disable-dev-shm-usage"]


def chromium_path() -> str:
    """The browser's path, installed by the project's script where it is missing (a one-time apt-get, about
    35 s here); the calling test skips, saying why, only where it cannot be installed (no apt-get, not root)."""
    done = subprocess.run(["sh", str(INSTALL)], capture_output=True, text=True, timeout=900)
    if done.returncode:
        reason = (done.stderr or done.stdout).strip()
        print(f"no browser: {reason}")
        pytest.skip(f"no headless browser could be installed by scripts/install-chromium: {reason}")
    return done.stdout.strip().splitlines()[-1]


def benign_failure(request) -> bool:
    """A media element's own range request that Chromium cancelled as it buffered (net::ERR_ABORTED on a
    video, seen on the gallery's 16 videos under load): not a failure of the page; each video's playing is
    checked on its own."""
    return request.resource_type == "media" and request.failure == "net::ERR_ABORTED"


def launch(playwright, executable: str):
    """A headless Chromium browser of ``playwright`` (sync API)."""
    return playwright.chromium.launch(executable_path=executable, args=LAUNCH_ARGS)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # one line a request would bury the test's own output
        pass


@contextlib.contextmanager
def serve(folder: Path):
    """An HTTP server for ``folder`` on 127.0.0.1 (a free port) in a thread; yields its base URL, ending in /."""
    handler = functools.partial(_QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_port}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)
