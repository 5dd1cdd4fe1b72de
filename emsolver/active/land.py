"""Land et al. 2012 active tension (J Physiol 590:4553), as numba point kernels.

States (one (4, n) float64 array): TRPN (Ca-bound troponin C fraction), XB (cross-bridge
activation), Q1, Q2 (velocity-dependence variables, Q = Q1 + Q2). Inputs per step: Ca_i in mM
(TT06 units; converted to uM here, where the model's Ca50 lives), fibre stretch lambda and
dlambda/dt in 1/ms. Output T_A [kPa] = T_ref h(lambda) g(Q) XB along the deformed fibre.

Per point, T_ref and Ca50 may carry the factors s_T and s_Ca of the cell's Pi and pH
(emsolver/active/metabolites.py; `set_myofilament_scales`, all 1 by default, which leaves every
result bit-for-bit as without them): T_A = s_T T_ref h g XB, Ca50 = s_Ca Ca50_ref (1 + ...).

    dTRPN/dt = k_TRPN [ (Ca_i/Ca50)^n_TRPN (1 - TRPN) - TRPN ],  Ca50 = Ca50_ref (1 + beta1 (l - 1))
    dXB/dt   = k_XB [ R (1 - XB) - XB ],                  R = (TRPN/TRPN_50)^n_XB  ("hill", default)
          or = k_XB [ P (1 - XB) - XB / P ],              P = sqrt(R)              ("permtot")
    dQi/dt   = A_i dlambda/dt - alpha_i Q_i                         (i = 1, 2)
    g(Q) = (a Q + 1)/(1 - Q) (Q < 0),  (1 + (a + 2) Q)/(1 + Q) (Q >= 0)
    h(lambda) = max(0, 1 + beta0 (l + min(l, 0.87) - 1.87)),        l = min(lambda, 1.2)

Both XB forms have the same steady state XB = R/(1 + R) (the published force-Ca Hill relation);
they differ only in the XB rate, k_XB (1 + R) versus k_XB (P + 1/P). The default "hill" form is
the one docs/models.md states, and with the TT06 epi Ca_i transient it reproduces docs/models.md's peak
tensions (about 24 kPa TT06 set, 94 kPa CARP set); "permtot" is the symmetric form used for
tropomyosin in Land 2017 and the shape the seed paper prints; it peaks ~15 % lower and later.

Deviation from the seed paper: its eq. (tension) prints dtrpn/dt = k_trpn (Ca_i/Ca50(..))^n_trpn,
i.e. without the (1 - TRPN) binding and -TRPN unbinding terms (TRPN would grow without bound),
and its XB equation multiplies by trpn_50 * trpn^n_Xb where the model has the ratio
(TRPN/TRPN_50). We implement the published Land 2012 equations above instead.

h(lambda) uses the form in docs/models.md (flag [F] in the Land 2017 codes; h = 1 + beta0 (lambda - 1)
for 0.87 < lambda <= 1.2); the clamp l <= 1.2 is applied to Ca50 as well, so that Ca50 stays
positive for any stretch (beta1 < 0).

Time integration over one step dt with Ca_i, lambda, dlambda/dt held (zero-order hold):
  * TRPN: its ODE is linear in TRPN for fixed Ca_i, so the exponential (Rush-Larsen) update is
    exact over the step.
  * XB: exponential (Rush-Larsen) update with R frozen at the step-midpoint TRPN; first order
    in dt in general, unconditionally stable, keeps 0 <= XB <= 1 (in the permtot form the rate
    k_XB / P reaches ~3/ms at diastolic TRPN, too stiff for forward Euler at tissue dt).
  * Q1, Q2: linear with constant forcing, integrated exactly.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numba
import numpy as np

from .. import kernel_cache

kernel_cache.install()   # before the kernels: cached by source content, not path

STATE_NAMES = ("TRPN", "XB", "Q1", "Q2")
XB_FORMS = ("hill", "permtot")


@dataclass(frozen=True)
class LandParameters:
    """Land 2012 parameters; units kPa, uM, 1/ms.

    Default = the set used with TT06 in CARP (docs/models.md, flag [2]): the tissue model couples
    Land to TT06, whose Ca_i transient (~0.1 -> 0.9 uM) this set was tuned for. The remaining
    values (k_TRPN, n_XB, k_XB [2]; beta0, beta1, a, A_i, alpha_i [M]) are the Land 2012 mouse
    values listed in docs/models.md. `LandParameters.carp()` gives the other public CARP set
    (T_ref 117.1 kPa, Ca50_ref 0.52 uM, TRPN_50 0.37, n_TRPN 1.54). `xb_form` selects the XB
    kinetics; the default "hill" is the form docs/models.md states and whose peak tensions it lists.
    """

    T_ref: float = 40.0          # kPa, reference tension
    Ca50_ref: float = 0.54       # uM, TRPN half-activation Ca at lambda = 1
    TRPN_50: float = 0.5         # TRPN at which XB is half activated
    n_TRPN: float = 2.7          # Hill coefficient of Ca binding to troponin C
    k_TRPN: float = 0.14         # 1/ms, troponin C unbinding rate
    n_XB: float = 3.38           # cooperativity of cross-bridge activation
    k_XB: float = 4.9e-3         # 1/ms, cross-bridge cycling rate
    beta0: float = 1.65          # length dependence of maximal tension
    beta1: float = -1.5          # length dependence of Ca sensitivity
    a: float = 0.35              # shape of the force-velocity curve g(Q)
    A1: float = -29.0            # fast Q amplitude (per unit dlambda)
    A2: float = 116.0            # slow Q amplitude
    alpha1: float = 0.1          # 1/ms
    alpha2: float = 0.5          # 1/ms
    xb_form: str = "hill"        # XB kinetics, "hill" or "permtot" (module docstring)

    def __post_init__(self):
        if self.xb_form not in XB_FORMS:
            raise ValueError(f"LandParameters.xb_form must be one of {XB_FORMS}, "
                             f"got {self.xb_form!r}")
        for name in ("T_ref", "Ca50_ref", "TRPN_50", "n_TRPN", "k_TRPN", "n_XB", "k_XB",
                     "alpha1", "alpha2"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"LandParameters.{name} must be > 0, got {getattr(self, name)}")
        if not self.TRPN_50 < 1.0:
            raise ValueError(f"LandParameters.TRPN_50 must be < 1, got {self.TRPN_50}")
        if not self.a > -1.0:
            raise ValueError(f"LandParameters.a must be > -1 (g(Q) positive), got {self.a}")

    @classmethod
    def tt06(cls) -> "LandParameters":
        """The set used with TT06 in CARP (the default)."""
        return cls()

    @classmethod
    def carp(cls) -> "LandParameters":
        """The other public CARP set (docs/models.md, first row, flag [2])."""
        return cls(T_ref=117.1, Ca50_ref=0.52, TRPN_50=0.37, n_TRPN=1.54)

    def as_array(self) -> np.ndarray:
        """The numeric fields in declaration order (the kernel's parameter vector)."""
        return np.array([v for k, v in asdict(self).items() if k != "xb_form"], dtype=np.float64)


# Index into LandParameters.as_array(), in field order.
_T_REF, _CA50, _TRPN50, _NTRPN, _KTRPN, _NXB, _KXB, _B0, _B1, _A, _A1, _A2, _AL1, _AL2 = range(14)
_TRPN_FLOOR = 1e-12     # keeps R = (TRPN/TRPN_50)^n_XB > 0 so 1/sqrt(R) is finite

# The breakpoints of h(lambda), shared by the numba kernels here and the UFL form of the
# implicit tension (emsolver/mechanics/active_stress.py; tests/test_land.py checks that both agree).
LAMBDA_MAX = 1.2        # upper clamp of lambda in h and Ca50 (Land 2017 codes, docs/models.md)
H_KNEE = 0.87           # below it h falls twice as fast
H_OFFSET = 1.87         # = 1 + H_KNEE, so that h(1) = 1


@numba.njit(cache=True, inline="always")
def h_lambda(lam: float, beta0: float) -> float:
    """Length dependence of maximal tension (docs/models.md)."""
    lc = min(lam, LAMBDA_MAX)
    return max(0.0, 1.0 + beta0 * (lc + min(lc, H_KNEE) - H_OFFSET))


@numba.njit(cache=True, inline="always")
def g_q(q: float, a: float) -> float:
    """Force-velocity factor g(Q) (Land 2012)."""
    if q < 0.0:
        return (a * q + 1.0) / (1.0 - q)
    return (1.0 + (a + 2.0) * q) / (1.0 + q)


@numba.njit(parallel=True, cache=True)
def _step_kernel(s, dt, cai_mM, lam, dlam, p, permtot, ca50_scale):
    e1 = np.exp(-p[_AL1] * dt)
    e2 = np.exp(-p[_AL2] * dt)
    for i in numba.prange(s.shape[1]):
        lc = min(lam[i], LAMBDA_MAX)
        ca50 = p[_CA50] * (1.0 + p[_B1] * (lc - 1.0)) * ca50_scale[i]
        cn = (max(cai_mM[i], 0.0) * 1.0e3 / ca50) ** p[_NTRPN]      # mM -> uM
        # TRPN: exact for fixed Ca_i (linear ODE)
        trpn0 = s[0, i]
        trpn_ss = cn / (1.0 + cn)
        trpn1 = trpn_ss + (trpn0 - trpn_ss) * np.exp(-p[_KTRPN] * (1.0 + cn) * dt)
        s[0, i] = trpn1
        # XB: Rush-Larsen with R at the midpoint TRPN
        tm = max(0.5 * (trpn0 + trpn1), _TRPN_FLOOR)
        r = (tm / p[_TRPN50]) ** p[_NXB]
        xb_ss = r / (1.0 + r)
        if permtot:
            pp = np.sqrt(r)
            rate = p[_KXB] * (pp + 1.0 / pp)
        else:
            rate = p[_KXB] * (1.0 + r)
        s[1, i] = xb_ss + (s[1, i] - xb_ss) * np.exp(-rate * dt)
        # Q_i: exact for constant dlambda/dt
        s[2, i] = s[2, i] * e1 + p[_A1] * dlam[i] / p[_AL1] * (1.0 - e1)
        s[3, i] = s[3, i] * e2 + p[_A2] * dlam[i] / p[_AL2] * (1.0 - e2)


@numba.njit(parallel=True, cache=True)
def _tension_kernel(s, lam, p, tension_scale, out):
    for i in numba.prange(s.shape[1]):
        out[i] = p[_T_REF] * h_lambda(lam[i], p[_B0]) * g_q(s[2, i] + s[3, i], p[_A]) * s[1, i] \
            * tension_scale[i]


def as_points(x, n: int, name: str) -> np.ndarray:
    """Broadcast a scalar or length-n array to a contiguous float64 array; ValueError otherwise."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,) \
            and x.flags.c_contiguous:
        return x     # what the conversions below return for it, without their cost per step
    arr = np.asarray(x, dtype=np.float64)
    arr = np.full(n, float(arr)) if arr.ndim == 0 else np.ascontiguousarray(arr)
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got shape {arr.shape}")
    return arr


def check_step_inputs(dt: float, n: int, cai, lam, dlam_dt):
    """Validate one step's inputs (shared by the active models); returns float64 arrays."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive finite time step in ms, got {dt}")
    cai = as_points(cai, n, "cai")
    lam = as_points(lam, n, "lam")
    dlam = as_points(dlam_dt, n, "dlam_dt")
    if not np.all(lam > 0.0):
        raise ValueError("lam (fibre stretch) must be > 0 everywhere")
    return cai, lam, dlam


class PointActiveModel:
    """What the point-kernel active models share: the (num_states, num_points) `states` array,
    the state protocol (emsolver/state.py) and the checks of the tension output."""

    state_names: tuple[str, ...]
    states: np.ndarray

    def __init__(self, num_points: int, params, params_type: type):
        if int(num_points) != num_points or num_points < 1:
            raise ValueError(f"num_points must be a positive integer, got {num_points}")
        if not isinstance(params, params_type):
            raise ValueError(f"params must be {params_type.__name__}, got "
                             f"{type(params).__name__}")
        self.params = params
        self._p = params.as_array()
        self.states = np.zeros((len(self.state_names), int(num_points)))

    @property
    def num_points(self) -> int:
        return self.states.shape[1]

    def state(self) -> dict[str, np.ndarray]:
        return {"states": self.states}

    def invalidate(self) -> None:
        """Nothing derived from the states is kept."""

    def reset_history(self) -> None:
        """No history: a step depends on the states and its inputs only."""

    def _output_points(self, lam, out: np.ndarray) -> np.ndarray:
        """lam as a per-point array; ValueError unless out is a float64 (num_points,) array."""
        lam = as_points(lam, self.num_points, "lam")
        if out.shape != (self.num_points,) or out.dtype != np.float64:
            raise ValueError(f"out must be a float64 array of shape ({self.num_points},)")
        return lam


class MyofilamentModel(PointActiveModel):
    """A Ca-driven point model whose maximal tension and Ca50 carry per-point factors (the
    metabolite sensitivity of emsolver/active/metabolites.py): `tension_scale` (s_T) and
    `ca50_scale` (s_Ca), 1 everywhere until set_myofilament_scales."""

    def __init__(self, num_points: int, params, params_type: type):
        super().__init__(num_points, params, params_type)
        self.tension_scale = np.ones(self.num_points)
        self.ca50_scale = np.ones(self.num_points)

    def set_myofilament_scales(self, tension_scale, ca50_scale) -> None:
        """Set s_T and s_Ca (scalars or per-point arrays, > 0)."""
        t = as_points(tension_scale, self.num_points, "tension_scale")
        c = as_points(ca50_scale, self.num_points, "ca50_scale")
        if not (np.all(t > 0.0) and np.all(c > 0.0)):
            raise ValueError("tension_scale and ca50_scale must be > 0 everywhere")
        self.tension_scale, self.ca50_scale = t.copy(), c.copy()

    def handed_state(self, name: str) -> np.ndarray:
        """State `name` times s_T: what a tension solved with the mechanics multiplies by its
        T_ref h(lambda) g(Q) (emsolver/mechanics/active_stress.py), so that it carries s_T."""
        return self.states[self.state_names.index(name)] * self.tension_scale


class Land2012(MyofilamentModel):
    """Land 2012 active tension at `num_points` points (ActiveModel interface, ionic/base.py)."""

    state_names = STATE_NAMES

    def __init__(self, num_points: int, params: LandParameters = LandParameters()):
        # Resting state (all zero: no bound Ca, no cross-bridges, no velocity history);
        # TRPN/XB relax to their diastolic values within ~100 ms of any prescribed Ca_i.
        super().__init__(num_points, params, LandParameters)
        self._permtot = params.xb_form == "permtot"

    def step(self, dt: float, cai, lam, dlam_dt) -> None:
        """Advance states by dt [ms] with Ca_i [mM], lambda and dlambda/dt [1/ms] held."""
        cai, lam, dlam = check_step_inputs(dt, self.num_points, cai, lam, dlam_dt)
        _step_kernel(self.states, float(dt), cai, lam, dlam, self._p, self._permtot,
                     self.ca50_scale)

    def tension(self, lam, out: np.ndarray) -> None:
        """T_A [kPa] = s_T T_ref h(lambda) g(Q) XB into `out` (shape (num_points,))."""
        _tension_kernel(self.states, self._output_points(lam, out), self._p,
                        self.tension_scale, out)
