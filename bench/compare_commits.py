"""Bench of two commits side by side: an earlier commit's code and today's, one after the other in
one script (issue 30: "today's code and the new code side by side").

Run ``python bench/compare_commits.py`` (about 4 min): it exports commit ``--base`` (default
c94d2fb, the code issue 30 was measured on) into a temporary folder with ``git archive``, runs
that commit's own ``bench/bench.py`` there (its package on ``PYTHONPATH``) on the bench cases,
then today's ``bench/bench.py`` on ``--paths`` (default: the defaults and Anderson acceleration),
and prints the steady CPU s per simulated s, steps, Newton iterations and Jacobians per step and
the answers of each beside the base. The runs never overlap (timings on a shared machine).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def export_commit(commit: str, into: Path) -> Path:
    """The tree of ``commit`` unpacked under ``into`` (``git archive``; no worktree metadata)."""
    archive = into / "tree.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", commit], stdout=f, check=True)
    tree = into / "tree"
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    return tree


def run_bench(tree: Path, paths: list[str], cases: list[str], steady_s: float, out: Path) -> list[dict]:
    """Rows of ``tree``'s bench (its own package first on the path) written to and read from ``out``."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    command = [sys.executable, str(tree / "bench" / "bench.py"), "--paths", *paths, "--cases", *cases,
               "--steady-s", str(steady_s), "--json", str(out)]
    subprocess.run(command, env=env, check=True, cwd=str(tree))
    with open(out) as f:
        return json.load(f)["rows"]


def table(base: list[dict], new: list[dict], base_label: str) -> str:
    """Side-by-side lines: every new row against the base row of its case."""
    lines = [f"{'case':<11} {'code':<22} {'cpu/s':>7} {'x base':>7} {'steps/s':>8} {'newton':>7} {'jac':>5} "
             f"{'V [m/s]':>9} {'yaw [1/s]':>10}"]
    for row in base + new:
        ref = next(r for r in base if r["case"] == row["case"])
        label = base_label if row in base else f"today {row['path']}"
        lines.append(f"{row['case']:<11} {label:<22} {row['steady_cpu_per_sim']:7.2f} "
                     f"{row['steady_cpu_per_sim'] / ref['steady_cpu_per_sim']:7.2f} {row['steps_per_s']:8.0f} "
                     f"{row['newton_per_step']:7.2f} {row['jacobians_per_step']:5.2f} "
                     f"{row['steady_speed_m_per_s']:9.4f} {row['steady_yaw_rate_rad_per_s']:10.4f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="c94d2fb", help="the earlier commit (its own bench, path 'compiled')")
    ap.add_argument("--paths", nargs="*", default=["compiled", "anderson"], help="today's bench paths")
    ap.add_argument("--cases", nargs="*", default=["step-steer", "pivot-turn"])
    ap.add_argument("--steady-s", type=float, default=1.0)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-base-") as tmp:
        tmp = Path(tmp)
        tree = export_commit(args.base, tmp)
        base = run_bench(tree, ["compiled"], args.cases, args.steady_s, tmp / "base.json")
        new = run_bench(ROOT, args.paths, args.cases, args.steady_s, tmp / "new.json")
    print()
    print(table(base, new, f"{args.base} compiled"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
