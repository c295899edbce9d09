"""Building the documentation site for the tests (tests/test_site.py, tests/test_tutorials.py): ``mkdocs build
--strict`` as `make docs` runs it, and which of its log lines are warnings."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

# Plugins print a banner about MkDocs 2 that starts with "WARNING" (it is not a build warning); these turn it off.
QUIET = {"NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
# Lines with WARNING that do not come from MkDocs and that no page can avoid, each with why:
NOT_MKDOCS = (
    # ipykernel 7, the kernel nbclient starts to execute a notebook, on its 127.0.0.1 TCP sockets
    re.compile(r"^\[IPKernelApp\] WARNING \| Kernel is running over TCP without encryption\."),
    # nbconvert's HTML exporter: its templates give a cell's image output (a matplotlib figure) no alt text
    re.compile(r"^WARNING:traitlets:Alternative text is missing on \d+ image\(s\)\.$"),
)


def build(config: Path, site: Path, timeout: float = 1800) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(config),
                           "--site-dir", str(site)], cwd=config.parent, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **QUIET})
    return done, time.perf_counter() - t0


def warnings(output: str) -> list[str]:
    return [line for line in output.splitlines()
            if "WARNING" in line and not any(p.search(line) for p in NOT_MKDOCS)]
