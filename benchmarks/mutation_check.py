"""A small mutation check of the core physics and the master: do the tests notice a wrong line?

Run: ``make mutants`` (``.venv/bin/python -m benchmarks.mutation_check [NAME ...]``), before a
landing. Each mutant of :data:`MUTANTS` is one hand-written wrong change of one line of the committed
code (``HEAD``): a sign, a factor, a check left out. In a detached worktree of ``HEAD`` (the checkout
is never touched) the mutant is applied alone and the tests that should kill it run on that tree
(its packages first on ``PYTHONPATH``, so the editable install of the checkout is not imported); a
mutant is *killed* when they fail, *survived* when they pass. The tests first run once unmutated:
they must pass. Prints one line per mutant and the survivors, writes
``benchmarks/results/mutants.json``; exits 1 if a mutant survived.

Mutants that need an FMU build are left out (the check stays in minutes); a mutant whose text is
not found (the code changed) is reported as ``stale`` for its maintainer to update.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: The packages of the tree, as their import names (a folder of links put first on PYTHONPATH).
PACKAGES = {
    "gearcosim": "orchestrator",
    "ersfd": "fmus/ersfd_damper/ersfd",
    "gearpair": "fmus/gear_8dof/gearpair",
}
#: Seconds one mutant's tests may take.
TIMEOUT = 900


@dataclass(frozen=True)
class Mutant:
    """One wrong change: ``old`` (found exactly once in ``path``) replaced by ``new``; ``tests`` are
    the pytest arguments that should fail on it."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


MASTER = "orchestrator/cosim/master.py"
MASTER_TESTS = ("tests/orchestrator/test_master.py",)
MUTANTS: tuple[Mutant, ...] = (
    Mutant(
        "master: the displacement check left out",
        MASTER,
        "if res_f <= tol_f and y_prev is not None and res_y <= tol_y and not changed:",
        "if res_f <= tol_f and y_prev is not None and not changed:",
        MASTER_TESTS,
    ),
    Mutant(
        "master: Aitken's factor with the wrong sign",
        MASTER,
        "self.omega = -self.omega * float(self.r_prev @ dr) / denom",
        "self.omega = self.omega * float(self.r_prev @ dr) / denom",
        MASTER_TESTS,
    ),
    Mutant(
        "master: IQN-ILS's secant step with the wrong sign",
        MASTER,
        "nxt = ut + c @ np.array(cols_W)",
        "nxt = ut - c @ np.array(cols_W)",
        MASTER_TESTS,
    ),
    Mutant(
        "master: the linear predictor holds the last value",
        MASTER,
        "u = 2.0 * self._u - self._u_prev",
        "u = self._u + 0.0 * self._u_prev",
        MASTER_TESTS,
    ),
    Mutant(
        "master: the displacement estimate always converged",
        MASTER,
        "res_y *= res_f / du",
        "res_y *= 0.0",
        MASTER_TESTS,
    ),
    Mutant(
        "native: a failing chunk not redone step by step",
        "orchestrator/run/backends.py",
        "t_c, y_c, error = self._until_failure(t_start, y, n, exc)",
        "t_c, y_c, error = np.array([t_start]), y[None, :], exc",
        ("tests/orchestrator/test_native_chunk_redo.py",),
    ),
    Mutant(
        "folder lock: a nested acquire does not count",
        "orchestrator/run/outdir.py",
        "            held[1] += 1\n",
        "            held[1] += 0\n",
        ("tests/reliability/test_folders.py",),
    ),
    Mutant(
        "scenario: a communication step of 0 s allowed",
        "orchestrator/scenario/schema.py",
        '"time.step": Interval(0.0, lo_open=True, unit="s"),',
        '"time.step": Interval(0.0, lo_open=False, unit="s"),',
        ("tests/reliability/test_validation.py", "tests/orchestrator/test_scenario.py"),
    ),
    Mutant(
        "gear: RK4's third stage weighted 1 instead of 2",
        "fmus/gear_8dof/gearpair/dynamics.py",
        "out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])",
        "out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 1.0 * k3[i] + k4[i])",
        ("tests/gearpair",),
    ),
    Mutant(
        "gear: the backlash gap closed on the negative side",
        "fmus/gear_8dof/gearpair/mesh.py",
        "        return lam + b_c\n",
        "        return lam - b_c\n",
        ("tests/gearpair",),
    ),
    Mutant(
        "films: the Reynolds coefficient (h/c)^2 instead of ^3",
        "fmus/ersfd_damper/ersfd/reynolds.py",
        "            out[a, b] = t * t * t\n",
        "            out[a, b] = t * t\n",
        ("tests/ersfd/test_closed_forms.py", "tests/ersfd/test_exact_2d.py"),
    ),
    Mutant(
        "elastic ring (compiled): a boss contact that pulls",
        "fmus/ersfd_damper/ersfd/ring_nb.py",
        "fin = kc * max(s_in, 0.0)",
        "fin = kc * s_in",
        ("tests/ersfd/test_ring_nb.py",),
    ),
    Mutant(
        "elastic ring: RK4's third stage weighted 1 instead of 2",
        "fmus/ersfd_damper/ersfd/ring_dynamics.py",
        "return RingStep(d + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k4, 0)",
        "return RingStep(d + h / 6.0 * (k1 + 2.0 * k2 + 1.0 * k3 + k4), k4, 0)",
        ("tests/ersfd/test_ring_stepping.py",),
    ),
)


def _links(tree: Path) -> Path:
    """A folder of links to the tree's packages (first on PYTHONPATH: before the editable install)."""
    folder = tree / ".mutant-path"
    folder.mkdir(exist_ok=True)
    for name, rel in PACKAGES.items():
        (folder / name).symlink_to(tree / rel)
    return folder


def _pytest(tree: Path, links: Path, tests: tuple[str, ...]) -> tuple[int, float, str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(links), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests]
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=TIMEOUT)
        code, text = out.returncode, out.stdout + out.stderr
    except subprocess.TimeoutExpired:
        code, text = -1, f"timed out after {TIMEOUT} s"
    lines = [x for x in text.strip().splitlines() if x.strip()]
    return code, time.perf_counter() - t, lines[-1] if lines else ""


def main(argv: list[str] | None = None) -> int:
    names = argv if argv is not None else sys.argv[1:]
    chosen = [m for m in MUTANTS if not names or any(n in m.name for n in names)]
    tmp = Path(tempfile.mkdtemp(prefix="gcs-mutants-"))
    tree = tmp / "tree"
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), "HEAD"],
        check=True,
        capture_output=True,
    )
    results = []
    passed: dict[tuple[str, ...], tuple[int, str]] = {}
    try:
        links = _links(tree)
        for m in chosen:
            path = tree / m.path
            text = path.read_text()
            if text.count(m.old) != 1:
                results.append(
                    {"mutant": m.name, "result": "stale", "detail": f"{m.path}: text not found once"}
                )
                print(f"  stale     {m.name}")
                continue
            if m.tests not in passed:  # unmutated: the tests must pass (once per set of tests)
                code, secs, last = _pytest(tree, links, m.tests)
                passed[m.tests] = (code, last)
            code, last = passed[m.tests]
            if code != 0:
                results.append(
                    {"mutant": m.name, "result": "error", "detail": f"unmutated tests fail: {last}"}
                )
                print(f"  error     {m.name}: the unmutated tests fail ({last})")
                continue
            path.write_text(text.replace(m.old, m.new))
            try:
                code, secs, last = _pytest(tree, links, m.tests)
            finally:
                path.write_text(text)
            result = "survived" if code == 0 else "killed"
            results.append(
                {"mutant": m.name, "result": result, "seconds": secs, "tests": list(m.tests), "detail": last}
            )
            print(f"  {result:9s} {m.name}  ({secs:.0f} s: {last})")
    finally:
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], capture_output=True
        )
        shutil.rmtree(tmp, ignore_errors=True)
    survivors = [r["mutant"] for r in results if r["result"] != "killed"]
    out = {"revision": _revision(), "mutants": results, "not_killed": survivors}
    if not names:
        (REPO / "benchmarks" / "results" / "mutants.json").write_text(json.dumps(out, indent=2) + "\n")
    print(
        f"  {len(results) - len(survivors)} of {len(results)} killed"
        + (f"; not killed: {survivors}" if survivors else "")
    )
    return 1 if survivors else 0


def _revision() -> str:
    out = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip()


if __name__ == "__main__":
    sys.exit(main())
