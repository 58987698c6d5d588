"""CI runs the linter: ruff, configured in pyproject.toml ([tool.ruff]), over the whole tree."""

import subprocess
import sys
from pathlib import Path


def test_ruff_finds_nothing():
    root = Path(__file__).parents[1]
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(root)], capture_output=True, text=True, cwd=root)
    assert r.returncode == 0, r.stdout + r.stderr
