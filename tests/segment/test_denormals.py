"""Denormal floats are flushed in every thread of a run, torch's intra-op pool included.

Each case runs in a fresh interpreter: the flag is per thread and inherited by the threads a thread
starts, so what matters is whether it was set before torch's thread pool started.
"""

import subprocess
import sys
import textwrap

# torch's multiply of 4M denormals (1e-39 < float32's smallest normal) on 2 threads: the count that stay denormal
COUNT_KEPT = """
import numpy
import torch
from faceparts_pipeline.segment.train import flush_denormals
torch.set_num_threads(2)
x = torch.from_numpy(numpy.full(4_000_000, 1e-39, dtype=numpy.float32))  # numpy: made without starting torch's pool
{before}
print(int(torch.count_nonzero(x * 1.0)))
"""


def _kept(before: str = "") -> int:
    code = textwrap.dedent(COUNT_KEPT.format(before=before))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1])


def test_denormals_are_kept_by_default():
    assert _kept() == 4_000_000


def test_flushing_before_the_pool_starts_flushes_them_in_every_thread():
    assert _kept(before="flush_denormals()") == 0


def test_flushing_after_the_pool_started_leaves_its_other_thread_keeping_them():
    # why the flag is set when a session or a Dask worker starts: set later, only this thread's share flushes
    kept = _kept(before="(torch.ones(4_000_000) * 2.0).sum()\nflush_denormals()")
    assert 0 < kept < 4_000_000


def test_a_kedro_session_flushes_them_before_any_node_runs():
    code = textwrap.dedent(
        """
        import numpy
        import torch
        from faceparts_pipeline.hooks import DenormalsHook
        torch.set_num_threads(2)
        x = torch.from_numpy(numpy.full(4_000_000, 1e-39, dtype=numpy.float32))
        DenormalsHook().after_context_created(context=None)
        print(int(torch.count_nonzero(x * 1.0)))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout.split()[-1]) == 0
