"""The Python snippets of docs/python.md run as written (doctested): every ```python block,
in order, in one namespace."""

import pathlib
import re

REPO = pathlib.Path(__file__).resolve().parents[2]


def python_blocks(text: str) -> list:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_python_md_has_snippets_and_they_run():
    text = (REPO / "docs" / "python.md").read_text(encoding="utf-8")
    blocks = python_blocks(text)
    assert len(blocks) >= 3, "docs/python.md should show runnable examples"
    namespace: dict = {}
    for i, block in enumerate(blocks):
        code = compile(block, f"docs/python.md, python block {i + 1}", "exec")
        exec(code, namespace)  # noqa: S102 - the documentation's own examples
    assert "fitness" in namespace and namespace["fitness"].shape == (4, 2)
