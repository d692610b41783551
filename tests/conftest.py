"""Suite-wide settings: numba caches per xdist worker, quick studies run once per session,
tests sharing a module's fixture kept on one worker.

The suite runs on several processes (pytest-xdist, ``-n auto --dist loadgroup`` in pyproject's
addopts). Three rules keep that correct and fast:

- Numba kernels are compiled with ``cache=True``. Two workers compiling two signatures of one
  kernel at once can write the same cache entry (both read the index, both pick data file 1):
  the index may then name one signature and the file hold the other. So each worker keeps its
  own cache folder (``NUMBA_CACHE_DIR``, under ``.pytest_cache/numba/``, kept between sessions),
  set here before any test module imports numba and inherited by the processes a test starts.
- The quick studies (``studies/*/compute.py --quick``) are the bulk of the suite. Each of their
  runs (a packing, a friction) is a test of its own in test_study_cases.py, scheduled first, so
  the workers share them; a file lock per run in the session's shared temporary folder makes
  sure each runs once, and the study tests (test_study_*.py, scheduled last) find every run
  done: their compute.main reuses the finished runs and only analyses them.
- The workers fill the cores, so each runs numba's parallel loops on one thread
  (``numba.set_num_threads(1)``; tests of the thread count set their own).
- A module-scoped fixture (a compaction run shared by several tests) would be computed by every
  worker that runs one of its tests: all tests using such a fixture of this folder form one
  xdist group, so it is computed once.
"""

import contextlib
import os
from collections.abc import Callable
from pathlib import Path

import pytest

_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER:
    _base = os.environ.get("NUMBA_CACHE_DIR") or Path(__file__).parents[1] / ".pytest_cache"
    os.environ["NUMBA_CACHE_DIR"] = str(Path(_base) / "numba" / _WORKER)


def pytest_configure(config):
    """One numba thread per xdist worker (module docstring)."""
    if _WORKER:
        import numba

        numba.set_num_threads(1)


_HERE = Path(__file__).resolve().parent
CASES_MODULE = "test_study_cases.py"
STUDY_MODULE_PREFIX = "test_study_"


# --- quick studies ----------------------------------------------------------------------------


def _runner(folder_name: str, scene: str, build: Callable) -> Callable[[Path], dict]:
    """A function running (or reusing) one case in OUT/folder_name; returns its summary."""
    from studies import common

    return lambda out: common.run_case(out / folder_name, scene, build(), progress=None)


def study_cases(study: str) -> dict[str, Callable[[Path], dict]]:
    """{case: runner} of a study's quick size, each scene and packing built as its compute.main
    builds them (compute.main then reuses the finished run; were they to differ, it would run
    the case again itself: slower, never wrong)."""
    if study == "cu_packings_2d":
        from studies.cu_packings_2d import compute

        return {
            kind: _runner(
                kind,
                compute.scene_for(compute.QUICK, kind),
                lambda kind=kind, n=n: compute.build_packing(kind, n),
            )
            for kind, n in compute.QUICK.discs.items()
        }
    if study == "cu_release_2d":
        from studies.cu_release_2d import compute

        size = compute.QUICK
        return {
            "compact": _runner(
                "compact", compute.scene_for(size), lambda: compute.build_packing(size)
            )
        }
    if study == "feal_2d":
        from studies.feal_2d import compute

        size, scene = compute.QUICK, compute.scene_for(compute.QUICK)
        return {
            name: _runner(name, scene, lambda v=vibrated: compute.build_packing(v, size.discs))
            for name, vibrated in compute.PACKINGS.items()
        }
    if study == "ti64_hvc_2d":
        from studies.ti64_hvc_2d import compute

        size = compute.QUICK
        packing = compute.build_packing(size.discs, size.width, size.seed)
        return {
            f"mu_{mu:.2f}": _runner(
                f"mu_{mu:.2f}", compute.scene_for(size, mu, packing.die.height), lambda: packing
            )
            for mu in size.frictions
        }
    raise KeyError(f"no quick study {study!r}")


class QuickStudies:
    """The quick studies, run into ROOT/<study>/ (a folder all workers of a session share)."""

    def __init__(self, root: Path):
        self.root = root

    def folder(self, study: str) -> Path:
        """The study's output folder (compute.main's ``-o``)."""
        path = self.root / study
        path.mkdir(parents=True, exist_ok=True)
        return path

    def _lock(self, study: str, case: str):
        from filelock import FileLock

        return FileLock(self.folder(study) / f".{case}.lock")

    def run_case(self, study: str, case: str) -> dict:
        """Run one case of a study, or wait for the worker running it; returns its summary."""
        with self._lock(study, case):
            return study_cases(study)[case](self.folder(study))

    def results(self, study: str) -> dict:
        """compute.main(--quick) of the study, every run done once in the session: cases no
        worker holds are run here, then the others are waited for."""
        from filelock import Timeout

        cases = study_cases(study)
        busy = []
        for case in sorted(cases):
            lock = self._lock(study, case)
            try:
                lock.acquire(timeout=0)
            except Timeout:
                busy.append(case)
                continue
            try:
                cases[case](self.folder(study))
            finally:
                lock.release()
        for case in busy:
            self.run_case(study, case)
        compute = __import__(f"studies.{study}.compute", fromlist=["main"])
        with contextlib.ExitStack() as held:  # no run folder changes under main
            for case in sorted(cases):
                held.enter_context(self._lock(study, case))
            return compute.main(["--quick", "-o", str(self.folder(study)), "--quiet"])


@pytest.fixture(scope="session")
def quick_studies(tmp_path_factory: pytest.TempPathFactory) -> QuickStudies:
    """The session's quick studies, in the temporary folder the xdist workers share."""
    root = tmp_path_factory.getbasetemp()
    return QuickStudies((root.parent if _WORKER else root) / "quick_studies")


@pytest.fixture(scope="session")
def full_size_study() -> Callable[..., tuple[dict, Path]]:
    """A loader of a study's finished full-size run for the ``-m study`` tests:
    ``load(study, finished, options="")`` returns (results.json, its folder) from
    :func:`studies.common.full_size_results`, skips naming the command (with ``options``) that
    makes it when there is none, and fails when ``finished(results)`` says it is not a finished
    full-size run."""
    from studies import common

    def load(study: str, finished: Callable[[dict], bool], options: str = ""):
        path, results = common.full_size_results(study)
        command = f"python -m studies.{study}.compute -o {path.parent} {options}".rstrip()
        if results is None:
            pytest.skip(f"no full-size run at {path}: {command}")
        if results.get("size") != "full" or not finished(results):
            pytest.fail(f"{path} is not a finished full-size run ({command})")
        return results, path.parent

    return load


# --- scheduling -------------------------------------------------------------------------------


def _module_fixtures(item: pytest.Item) -> list[str]:
    """The module-, class- or package-scoped fixtures of this folder that ``item`` uses (session
    fixtures here share their work through files, not through a worker)."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return []
    shared = []
    for name in item.fixturenames:
        definitions = info.name2fixturedefs.get(name, ())
        if not definitions:
            continue
        definition = definitions[-1]
        code = getattr(definition.func, "__code__", None)
        if definition.scope in ("function", "session") or code is None:
            continue
        source = Path(code.co_filename).resolve()
        if _HERE in source.parents:
            shared.append(f"{source.name}::{name}")
    return shared


def _rank(item: pytest.Item) -> int:
    """0: the quick-study runs (first, so the workers share them); 2: the study tests (last,
    when every run is done); 1: the rest."""
    name = item.path.name
    if name == CASES_MODULE:
        return 0
    return 2 if name.startswith(STUDY_MODULE_PREFIX) else 1


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Order the tests by :func:`_rank` (xdist keeps the order: --no-loadscope-reorder) and put
    the tests sharing a module fixture (directly or through a chain of tests) in one group."""
    items.sort(key=_rank)  # stable: collection order within a rank
    parent: dict[str, str] = {}

    def find(key: str) -> str:
        while parent.setdefault(key, key) != key:
            parent[key] = parent[parent[key]]
            key = parent[key]
        return key

    used = {item.nodeid: _module_fixtures(item) for item in items}
    for names in used.values():
        for name in names[1:]:
            parent[find(name)] = find(names[0])
    for item in items:
        if used[item.nodeid]:
            item.add_marker(pytest.mark.xdist_group(find(used[item.nodeid][0])))
