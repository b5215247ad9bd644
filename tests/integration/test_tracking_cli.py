"""``bunker-exudyn run tracking --model reduced`` as a user runs it (a subprocess of the installed
command): the closed loop reaches the path's end and writes its files."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def test_tracking_cli_with_the_reduced_model(tmp_path):
    exe = str(Path(sys.executable).with_name("bunker-exudyn"))
    done = subprocess.run([exe, "run", "tracking", "--model", "reduced", "--terrain", "linoleum", "--path",
                           "figure-eight", "--out", str(tmp_path / "t"), "--quiet"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["model"] == "reduced" and summary["reached_path_end"]
    for name in ("result.h5", "summary.json", "tracking.png"):
        assert (tmp_path / "t" / name).is_file()
