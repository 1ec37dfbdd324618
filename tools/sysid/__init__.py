"""System identification of the akro airframe from an akrod tlog (thesis ch. 5 as a tool).

    python -m tools.sysid fit LOG.tlog [--validate LOG2.tlog] [--reference params/akroheli.toml] --out DIR
    python -m tools.sysid fly --connect udpin:0.0.0.0:14550
"""
import os

# The fits evaluate thousands of tiny (≤ 4×4) matrix exponentials; a multi-threaded BLAS makes each
# one ~50× slower on a shared machine. Must be set before numpy loads its BLAS.
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
