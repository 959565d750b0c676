"""The README's Python snippets run as written (in order, as one session)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 3
    namespace: dict = {}
    exec(compile("import numpy as np\n" + "\n".join(blocks), str(README), "exec"), namespace)
    assert "robot" in namespace
