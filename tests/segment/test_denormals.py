"""Training flushes denormal floats on the CPU (they made late epochs 4x slower) and turns it off after."""

import torch

from faceparts_pipeline.segment.train import flushed_denormals

TINY = 1e-39  # below float32's smallest normal (1.18e-38): a denormal


def test_denormals_flush_inside_the_block_only():
    x = torch.tensor([TINY], dtype=torch.float32)
    assert float(x * 1.0) > 0.0  # the default keeps denormals
    with flushed_denormals():
        assert float(torch.tensor([TINY], dtype=torch.float32) * 1.0) == 0.0
    assert float(torch.tensor([TINY], dtype=torch.float32) * 1.0) > 0.0


def test_the_flag_is_restored_when_the_block_raises():
    try:
        with flushed_denormals():
            raise RuntimeError("training failed")
    except RuntimeError:
        pass
    assert float(torch.tensor([TINY], dtype=torch.float32) * 1.0) > 0.0
