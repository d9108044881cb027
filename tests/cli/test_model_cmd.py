"""``uvms model``: the summary shows Table I and its degeneracy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from uvms.cli.main import main

DATA = Path(__file__).resolve().parents[1] / "data"


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "uvms.cli.main", *args], capture_output=True, text=True, check=False
    )


def test_model_robcutt2_shows_theta3_and_theta4_do_not_move_the_grasper() -> None:
    proc = _run("model", "robcutt2")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "189.95" in out and "415.00" in out
    line = next(s for s in out.splitlines() if "do NOT move" in s)
    assert "theta_3" in line and "theta_4" in line
    moving = next(s for s in out.splitlines() if "joints that move" in s)
    assert "theta_1" in moving and "theta_2" in moving and "theta_3" not in moving
    assert "rank 2" in out


def test_model_of_a_6_joint_file_reports_only_the_flange_roll_as_not_moving(capsys) -> None:
    # arm6's last joint turns about an axis through the tool point: it cannot move it.
    main(["model", str(DATA / "arm6.toml")])
    out = capsys.readouterr().out
    assert "6 joints" in out
    still = next(s for s in out.splitlines() if "do NOT move" in s)
    assert "theta_6" in still and "theta_5" not in still


def test_model_unknown_name_exits_2_with_one_line_and_no_traceback() -> None:
    proc = _run("model", "no-such-robot")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert "no-such-robot" in proc.stderr
    assert "Traceback" not in proc.stderr
