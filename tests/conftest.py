import os
from pathlib import Path

# One BLAS / OpenMP thread per test process (unless the caller set a count): the xdist workers
# already fill the cores, and OpenBLAS threads spinning beside them cost about a sixth of the
# suite's CPU time (measured). Set before numpy is first imported (matplotlib imports it).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")
os.environ.setdefault("WORKBENCH_PROGRESS", "0")

# Test files that share the session fixtures below run on one xdist worker (one group), so that
# what the fixtures compute is computed once; every other file is a group of its own (its module
# fixtures computed once, as with ``--dist loadfile``).
SHARED_RUNS_GROUP = "shared_case_runs"
SHARED_RUNS_FILES = {"test_report_browser.py", "test_cli.py", "test_cli_parallel.py",
                     "test_electrodynamic_isolator.py"}
QUICK_SERIAL_CASES = ["fifth_order_isolator", "dynamic_absorber", "passive_isolators"]


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = Path(str(item.fspath)).name
        item.add_marker(pytest.mark.xdist_group(SHARED_RUNS_GROUP if name in SHARED_RUNS_FILES else name))


@pytest.fixture(scope="session")
def quick_reports(tmp_path_factory) -> Path:
    """One reports folder, written by the command line, shared by the tests that read real reports:

    ``workbench run fifth_order_isolator dynamic_absorber passive_isolators -j 1 --quick`` (the
    serial run) and ``workbench run electrodynamic_isolator --quick --set m1=45``, then the index
    of the four. The tests only read it.
    """
    from workbench import cli
    from workbench.report import write_index

    out = tmp_path_factory.mktemp("quick_reports")
    assert cli.main(["run", *QUICK_SERIAL_CASES, "-j", "1", "--quick", "--out", str(out)]) == 0
    assert cli.main(["run", "electrodynamic_isolator", "--quick", "--set", "m1=45", "--out", str(out)]) == 0
    write_index(out, {n: None for n in QUICK_SERIAL_CASES + ["electrodynamic_isolator"]})
    return out
