"""The README's Python example runs, and prints what its comments say."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs(tmp_path, monkeypatch):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has a Python example"
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], str(README), "exec"), {"__name__": "readme"})
    printed = out.getvalue()
    # the comment after the first print states its output
    stated = re.search(r"print\(EBZ200\.dynamics\.modal_summary\(\)\)\n# (.*)\n", blocks[0]).group(1)
    assert stated in printed
    assert "Roadway(arch" in printed
    for png in ("swing.png", "roof.png", "roadway.png"):
        assert (tmp_path / png).stat().st_size > 10_000
