"""tools/loop_ab.py finds the loop function in a revision's source, or says it cannot."""

from __future__ import annotations

from pathlib import Path

import pytest

from tools import loop_ab

ROOT = Path(__file__).resolve().parents[2]


def test_the_loop_function_is_cut_out_of_its_module_without_its_decorator() -> None:
    text = (ROOT / loop_ab.LOOP).read_text()
    source = loop_ab._function_source(text, "run_chunk")
    assert source.startswith("def run_chunk(") and "@jit" not in source.splitlines()[0]
    assert "return written" in source.rstrip().splitlines()[-1]
    compile(source, "run_chunk", "exec")  # a whole function, nothing cut off


def test_a_revision_without_the_function_is_a_one_line_exit() -> None:
    with pytest.raises(SystemExit, match="no function 'run_chunk'"):
        loop_ab._function_source("def other():\n    return 1\n", "run_chunk")
