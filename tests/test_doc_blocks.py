"""Every Python block a user may paste runs as written: README.md and every Markdown page under docs/.

The fenced ```python blocks of one page run in order in one fresh namespace (a page is a declared
sequence: a later block may use an earlier block's names), in a temporary working directory, in a
subprocess of its own so that no page sees another's imports or state. A block that is not meant to
run says so on the line before its fence: ``<!-- no-run: the reason -->``; the reason is required. A page
whose blocks need an optional extra names its module once, ``<!-- requires: jax -->``: without it the page
is skipped, saying so (CI installs every extra, so there it runs).
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PAGES = sorted([ROOT / "README.md", ROOT / "CONTRIBUTING.md", *(ROOT / "docs").rglob("*.md")])
FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[\w+-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$",
                   re.MULTILINE | re.DOTALL)
NO_RUN = re.compile(r"<!--\s*no-run:\s*(?P<why>\S.*?)\s*-->\s*$")
REQUIRES = re.compile(r"<!--\s*requires:\s*(?P<module>[\w.]+)\s*-->")


def blocks(text: str) -> list[tuple[int, str, str | None]]:
    """The page's Python blocks: (line, code, the no-run reason or None)."""
    found = []
    for m in FENCE.finditer(text):
        if m.group("lang") not in ("python", "py", "pycon"):
            continue
        before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        skip = NO_RUN.search(before)
        indent = len(m.group("indent"))
        code = "\n".join(line[indent:] for line in m.group("body").splitlines())
        found.append((text.count("\n", 0, m.start()) + 1, code, skip.group("why") if skip else None))
    return found


def _pages_with_blocks():
    return [p for p in PAGES if p.exists() and blocks(p.read_text())]


def test_the_block_reader_finds_fences_and_no_run_marks():
    page = ("text\n```python\nx = 1\n```\n<!-- no-run: needs a display -->\n```python\nshow()\n```\n"
            "```sh\nmake\n```\n  ```python\n  y = 2\n  ```\n")
    assert blocks(page) == [(2, "x = 1", None), (6, "show()", "needs a display"), (12, "y = 2", None)]


def test_the_readme_has_a_quickstart_that_runs():
    assert any(why is None for _, _, why in blocks((ROOT / "README.md").read_text()))


@pytest.mark.parametrize("page", _pages_with_blocks(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_python_block_runs(page, tmp_path):
    """The page's runnable blocks, in order, in one namespace; a failure names the page and the line."""
    for module in REQUIRES.findall(page.read_text()):
        pytest.importorskip(module, reason=f"{page.relative_to(ROOT)} needs {module}, an optional extra that is "
                                           f"not installed here")
    parts = []
    for line, code, why in blocks(page.read_text()):
        if why is None:
            parts.append(f"exec(compile({code!r}, {f'{page.name}:{line}'!r}, 'exec'), ns)\n")
    if not parts:
        pytest.fail(f"{page.relative_to(ROOT)}: every Python block is marked no-run: nothing on it is tested")
    script = "ns = {'__name__': '__main__'}\n" + "".join(parts)
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{page.relative_to(ROOT)}: a block failed\n{done.stderr[-4000:]}"
