"""Output-error fit (prediction error method with an output-error predictor, eqs. 5.1-5.2).

The model is simulated from the measured servo command (operating-point means removed) and
compared with the measured output; V_N(Θ) = ½ Σ ε² is minimised with
scipy.optimize.least_squares. Per segment a constant output bias (gyro bias, trim error) is
projected out (variable projection), so only the model coordinates and the delay are searched.
Confidence intervals: cov = σ̂²·(JᵀJ)⁻¹ from the Jacobian at the optimum (95 %: ±1.96σ); derived
quantities by the delta method. Residuals of closed-loop flight are coloured, so the intervals are
a lower bound on the true uncertainty."""
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .errors import NotIdentifiableError
from .lti import discretise, simulate

Z95 = 1.959964
MAX_DELAY_S = 0.15
# Identifiability thresholds (documented in README): relative singular value of the scaled
# sensitivity matrix, and the largest relative 95 % half-width of a fitted coordinate.
RANK_TOL = 1e-6
MAX_REL_CI = 0.2
MIN_CHIRP_STD = 1e-4


@dataclass
class AxisData:
    """Mean-removed input/output of one segment; the cost uses samples [n_lead:]."""
    u: np.ndarray
    y: np.ndarray
    n_lead: int
    t_s: np.ndarray
    dt_s: float
    label: str = ""
    chirp_std: float = float("nan")
    u_raw: np.ndarray = None
    y_raw: np.ndarray = None


def axis_data(model, seg):
    """Input and output of `model` from a Segment."""
    log = seg.log
    u = log.u[seg.sl, model.extra["input"]]
    if "gyro" in model.extra:
        y = log.gyro_b_rad_s[seg.sl, model.extra["gyro"]]
    else:
        y = log.accel_b_m_s2[seg.sl, model.extra["accel"]]
    n_lead = seg.i_fit - seg.i0
    return AxisData(u=u - u.mean(), y=y - y[n_lead:].mean(), n_lead=n_lead, t_s=log.t_s[seg.sl],
                    dt_s=log.dt_s, label=seg.describe(), chirp_std=float(np.std(log.chirp_du[seg.i_fit:seg.i1])),
                    u_raw=u, y_raw=y)


def predict(model, theta, delay_s, d: AxisData, output="mean"):
    a, b, c = model.ss(theta)
    return simulate(discretise(a, b, c, d.dt_s, delay_s, output), d.u)


def _residual(model, theta, delay_s, data, output):
    out = []
    for d in data:
        e = (d.y - predict(model, theta, delay_s, d, output))[d.n_lead:]
        out.append(e - e.mean())          # the optimal bias, projected out
    return np.concatenate(out)


@dataclass
class Fit:
    model: object
    names: list                 # fitted coordinates (θ entries, then "delay_s" if estimated)
    x: np.ndarray
    cov: np.ndarray
    theta: np.ndarray
    delay_s: float
    delay_estimated: bool
    sigma: float                # residual std
    vaf: list                   # per segment, %
    data: list
    output: str
    singular_values: np.ndarray
    theta_of_x: object = field(repr=False, default=None)

    @property
    def vaf_total(self):
        y = np.concatenate([d.y[d.n_lead:] - d.y[d.n_lead:].mean() for d in self.data])
        r = _residual(self.model, self.theta, self.delay_s, self.data, self.output)
        return 100.0 * (1.0 - np.var(r) / np.var(y))

    def ci95(self, fn):
        """Value and 95 % half-width of fn(x) by the delta method (central differences)."""
        v = np.atleast_1d(np.asarray(fn(self.x), float))
        g = np.zeros((len(v), len(self.x)))
        for i in range(len(self.x)):
            h = 1e-6 * max(abs(self.x[i]), 1e-3)
            xp, xm = self.x.copy(), self.x.copy()
            xp[i] += h
            xm[i] -= h
            g[:, i] = (np.atleast_1d(fn(xp)) - np.atleast_1d(fn(xm))) / (2 * h)
        var = np.einsum("ij,jk,ik->i", g, self.cov, g)
        return v, Z95 * np.sqrt(np.maximum(var, 0.0))


def vaf(model, theta, delay_s, d: AxisData, output="mean"):
    e = (d.y - predict(model, theta, delay_s, d, output))[d.n_lead:]
    y = d.y[d.n_lead:]
    return 100.0 * (1.0 - np.var(e - e.mean()) / np.var(y - y.mean()))


def fit(model, data, x0, names, theta_of_x, delay_s=None, output="mean", what=None, starts=None):
    """Least-squares output-error fit. `theta_of_x` maps the searched vector (without delay) to
    the model's θ; delay_s=None estimates the delay. `starts` are further x0 candidates (the
    best final cost wins). Raises NotIdentifiableError for weak or rank-deficient data."""
    what = what or model.axis
    if not data:
        raise NotIdentifiableError(what, "no chirp segment for this axis in the log")
    for d in data:
        if not d.chirp_std > MIN_CHIRP_STD:
            raise NotIdentifiableError(what, f"{d.label}: chirp amplitude {d.chirp_std:.2g} is zero/too small")
    est_delay = delay_s is None
    names = list(names) + (["delay_s"] if est_delay else [])

    def resid(x):
        th = theta_of_x(x[:len(x) - est_delay] if est_delay else x)
        dl = x[-1] if est_delay else delay_s
        return _residual(model, th, dl, data, output)

    best = None
    for x_start in [np.asarray(x0, float)] + [np.asarray(s, float) for s in (starts or [])]:
        if est_delay:
            # coarse delay search at the start point, then the joint fit
            grid = np.arange(0.0, 0.101, 0.01)
            costs = [np.sum(resid(np.append(x_start, g)) ** 2) for g in grid]
            x_start = np.append(x_start, grid[int(np.argmin(costs))])
        lb = np.full(len(x_start), -np.inf)
        ub = np.full(len(x_start), np.inf)
        if est_delay:
            lb[-1], ub[-1] = 0.0, MAX_DELAY_S
        try:
            # far start points may visit unstable models whose response overflows: a bad trial
            # step, rejected by the trust region
            with np.errstate(over="ignore", invalid="ignore"):
                r = least_squares(resid, x_start, bounds=(lb, ub), x_scale="jac", jac="3-point",
                                  xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=400)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if best is None or r.cost < best.cost:
            best = r
    if best is None or not np.all(np.isfinite(best.x)):
        raise NotIdentifiableError(what, "the fit did not converge")
    x = best.x
    n_res, n_par = len(best.fun), len(x)
    sigma2 = 2.0 * best.cost / max(n_res - n_par, 1)
    j = best.jac
    scale = np.maximum(np.abs(x), 1e-3)
    s = np.linalg.svd(j * scale, compute_uv=False)
    rel = s / s[0] if s[0] > 0 else s
    if s[0] == 0 or rel[-1] < RANK_TOL:
        raise NotIdentifiableError(what, f"rank-deficient sensitivity (relative singular values {rel})")
    cov = sigma2 * np.linalg.inv(j.T @ j)
    half = Z95 * np.sqrt(np.diag(cov))
    n_model = n_par - est_delay
    worst = np.max(half[:n_model] / np.maximum(np.abs(x[:n_model]), 1e-9))
    if worst > MAX_REL_CI:
        k = int(np.argmax(half[:n_model] / np.maximum(np.abs(x[:n_model]), 1e-9)))
        raise NotIdentifiableError(what, f"too little excitation: 95 % interval of {names[k]} is "
                                         f"±{100 * worst:.0f} % (limit {100 * MAX_REL_CI:.0f} %)")
    theta = theta_of_x(x[:n_model])
    dl = x[-1] if est_delay else delay_s
    f = Fit(model=model, names=names, x=x, cov=cov, theta=np.asarray(theta, float), delay_s=float(dl),
            delay_estimated=est_delay, sigma=float(np.sqrt(sigma2)),
            vaf=[vaf(model, theta, dl, d, output) for d in data], data=data, output=output,
            singular_values=rel)
    f.theta_of_x = (lambda xx: theta_of_x(xx[:n_model]))
    return f


def sensitivity_singular_values(model, phys, names, delay_s, data, output="mean"):
    """Relative singular values of the output sensitivity to the physical parameters `names`
    (columns scaled by the parameter values) at `phys`: a zero one marks an unidentifiable
    direction, returned too (unit vector in scaled coordinates)."""
    base = dict(phys)

    def y_of(v):
        p = dict(base)
        p.update(dict(zip(names, v)))
        th = model.theta_from_phys(p)
        return np.concatenate([predict(model, th, delay_s, d, output)[d.n_lead:] for d in data])

    v0 = np.array([base[k] for k in names], float)
    cols = []
    for i in range(len(v0)):
        h = 1e-5 * abs(v0[i])
        vp, vm = v0.copy(), v0.copy()
        vp[i] += h
        vm[i] -= h
        cols.append((y_of(vp) - y_of(vm)) / (2 * h) * v0[i])
    j = np.column_stack(cols)
    _, s, vt = np.linalg.svd(j, full_matrices=False)
    return s / s[0], vt[-1]
