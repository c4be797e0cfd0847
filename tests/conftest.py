"""Suite-wide settings: one torch/BLAS thread (two threads slow SB3 5-9x on a shared 2-core box)."""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import torch  # noqa: E402  (after the thread variables, so BLAS reads them)

torch.set_num_threads(1)
