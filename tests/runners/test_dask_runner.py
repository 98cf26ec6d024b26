"""The Dask runner's cases (tests/runners/dask_cases.py) in a fresh Python process.

MLflow keeps one tracking store per URI string for a whole process, opened where the first run of the
process opened it: after other tests' runs in other throwaway projects the driver would log to that
first project's ``mlflow.db`` while the Dask workers open this project's. A fresh process is what
``kedro run --runner=...DaskRunner`` is, so the cases run in one.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def test_the_dask_runner_cases_pass_in_a_fresh_process():
    env = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"}
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rA", str(HERE / "dask_cases.py")],
        cwd=HERE.parents[1],
        capture_output=True,
        text=True,
        env=env,
        timeout=1800,
        check=False,
    )
    print(result.stdout[-6000:])
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-3000:]
    # every case ran: the cluster shape, segment on 2 x 1 and on 1 x 2, sweep, swap/evaluate, a failing node,
    # two errors that cannot be pickled, a lost worker
    assert re.search(r"^9 passed", result.stdout, re.M), result.stdout[-2000:]
