import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tools.sysid.tests import synthetic  # noqa: E402

T1 = 10.0          # short sweeps keep the suite fast
SPEEDS = [(5.0, 0.0), (10.0, 0.0), (15.0, 0.0), (0.0, 5.0), (0.0, 10.0)]
STEADY = [("fwd", 5), ("fwd", 10), ("fwd", 15), ("bwd", 5), ("bwd", 10), ("swd", 5), ("swd", 10)]


@pytest.fixture(scope="session")
def reference():
    return synthetic.reference_phys()


@pytest.fixture(scope="session")
def nominal_log():
    return synthetic.flight(seed=1, t1_s=T1, speeds=SPEEDS, steady=STEADY)


# ±30 % on the dynamic parameters, chosen so that every axis stays stable (Lp < −Aβ1s and
# Lp·Aβ1s + Lβ1s > 0, likewise pitch) as a flyable airframe must; Aβ1s, Bβ1c (the priors) stay.
PERTURBATION = {("roll", "lp"): 1.3, ("roll", "l_beta1s"): 1.3, ("roll", "a_dlat_star"): 0.7,
                ("pitch", "mq"): 1.3, ("pitch", "m_beta1c"): 1.3, ("pitch", "b_dlon_star"): 0.7,
                ("heave", "zw"): 1.3, ("heave", "zaz"): 0.7, ("heave", "zdcol"): 1.3,
                ("yaw", "b1"): 1.3, ("yaw", "b2"): 1.3, ("yaw", "b3"): 1.3, ("yaw", "a11"): 0.9,
                ("roll", "k_up"): 1.3, ("roll", "k_vp"): 0.7, ("pitch", "k_uq"): 0.7, ("pitch", "k_vq"): 1.3}


@pytest.fixture(scope="session")
def perturbed_phys(reference):
    import copy

    import numpy as np

    from tools.sysid.models import AXES
    p = copy.deepcopy(reference)
    for (sec, key), f in PERTURBATION.items():
        p[sec][key] *= f
    for axis, m in AXES.items():
        _, den = m.phys_tf({k: p[m.section][k] for k in m.phys_names})
        assert np.all(np.roots(den).real < 0), f"perturbed {axis} is unstable"
    return p


@pytest.fixture(scope="session")
def perturbed_log(perturbed_phys):
    return synthetic.flight(phys=perturbed_phys, seed=3, t1_s=T1, speeds=SPEEDS)


@pytest.fixture(scope="session")
def nominal_tlog(tmp_path_factory, nominal_log):
    return synthetic.write_tlog(nominal_log, tmp_path_factory.mktemp("tlog") / "nominal.tlog")
