"""docs/stepping.md's example runs as printed (its text block is the output)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "stepping.md"


def test_the_stepping_example_prints_what_the_page_shows() -> None:
    blocks = re.findall(r"^```(\w*)\n(.*?)^```$", DOC.read_text(), flags=re.S | re.M)
    (code, expected), *_ = [
        (code, blocks[i + 1][1]) for i, (lang, code) in enumerate(blocks) if lang == "python"
    ]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "docs/stepping.md", "exec"), {"__name__": "__stepping__"})
    assert out.getvalue() == expected


def test_the_page_names_every_public_attribute_of_the_two_classes() -> None:
    import uvms

    text = DOC.read_text()
    for cls in (uvms.MissionStepper, uvms.Plant, uvms.Command, uvms.TaskCommand):
        public = [n for n in dir(cls) if not n.startswith("_")]
        public += list(getattr(cls, "__dataclass_fields__", {}))
        for name in public:
            assert f"`{name}" in text or f".{name}" in text, (cls.__name__, name)
