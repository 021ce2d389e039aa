"""The joint's bending moment of the planar truth, from the paper.

A joint ties two rigid segments by N axial springs of stiffness kb at radius
r (Sec. 2.1). Its relative angle alpha (rad, positive when the tube sags,
so that the upper fibres close up) gives the paper's angle theta = |alpha|/2
(Eq. 2, Fig. 3: each segment deviates by theta from the chord; docs/model.md
reads it so), d_max = D sin(theta), the ovalisation xi of Eq. 6 and the
flattening delta of Eqs. 10-14 with its plastic memory. The moment acts
through the springs' reconfigured positions, about their centroid
(docs/model.md, "where the flattened springs act"):

    M = kb * sum_k (y_k'' - mean y'')^2 * (alpha - alpha_p)

with y'' the springs' heights along the bending plane after ovalisation
(y (1 - xi)) and flattening (moved onto the chord at r - delta on the
flattened side). With no flattening and no ovalisation the sum is N r^2 / 2,
the beam-theory moment of docs/model.md.

The truth's own joint effects (each a real change of the model, used to
hide a cause from the diagnosis): a rate factor (viscoelastic), an
elastic-plastic moment limit with hardening before the buckle and the
plastic rotation kept (pre-peak yield), a plastic hinge (a fraction of the
rotation past the buckle's onset is plastic and stays), and fracture (past a
moment or an angle the joint keeps a residual fraction of its moment).

Everything is vectorised over the joints of one tube. Units: mm, N, N mm,
rad; kb in N/mm.
"""
import numpy as np


class JointParams:
    """The paper's six parameters and the section, in the truth's units.

    kb_N_m, p_ov_per_m2, theta_b_deg, b, theta_b2_deg, b2_rad: as in a
    tubedem model file (the paper's units). D_mm, t_mm: tube; S_mm: segment
    length; N: springs a joint (a multiple of 4, the paper's rule, so that a
    spring sits on the bending plane)."""

    def __init__(self, kb_N_m, p_ov_per_m2, theta_b_deg, b, theta_b2_deg, b2_rad,
                 D_mm, t_mm, S_mm, N=20):
        if N % 4 or N < 4:
            raise ValueError("N = %r: expected a multiple of 4" % N)
        if not 0 <= theta_b_deg < theta_b2_deg:
            raise ValueError("expected 0 <= theta_b < theta_b2")
        self.kb = kb_N_m * 1e-3
        self.p_ov = p_ov_per_m2
        self.theta_b = np.radians(theta_b_deg)
        self.b = float(b)
        self.theta_b2 = np.radians(theta_b2_deg)
        self.b2 = float(b2_rad)
        self.D, self.t, self.S, self.N = float(D_mm), float(t_mm), float(S_mm), int(N)
        self.r = self.D / 2
        psi = 2 * np.pi * np.arange(self.N) / self.N
        self.y = self.r * np.sin(psi)  # spring heights on the bending plane, a spring at y = r
        self.y[np.abs(self.y) < 1e-12 * self.r] = 0.0
        # Eqs. 13-14: the second phase's constants from value and slope at theta_b2.
        x2 = min(self.b * (self.theta_b2 - self.theta_b), np.pi)
        d1 = self.r * (1 - np.cos(x2))
        slope = self.r * self.b * np.sin(x2) if x2 < np.pi else 0.0
        self.a2 = (self.theta_b2 + self.b2) ** 2 / self.b2 * slope
        self.c2 = d1 - self.a2 * self.theta_b2 / (self.theta_b2 + self.b2)
        self.cap = self.D - 2 * self.t


def flattening(p, theta):
    """delta(theta), Eqs. 10-14, capped at D - 2t. Eq. 10's cosine is held at
    its argument pi once reached (its slope is 0 there; docs/model.md)."""
    theta = np.asarray(theta, dtype=float)
    x = np.clip(p.b * (theta - p.theta_b), 0.0, np.pi)
    d1 = p.r * (1 - np.cos(x))
    d2 = p.a2 * theta / (theta + p.b2) + p.c2
    d = np.where(theta > p.theta_b2, d2, d1)
    return np.minimum(np.maximum(d, 0.0), p.cap)


def ovalisation(p, theta):
    """xi of Eq. 6, xi = p_ov (D/2)^2 d_max^2 / S^2 with d_max = D sin theta,
    limited to 1. p_ov in 1/m^2 as Table 2 prints it (docs/model.md), so the
    lengths go in metres."""
    dmax = p.D * np.sin(theta)
    xi = p.p_ov * (p.r * 1e-3) ** 2 * (dmax / p.S) ** 2
    return np.minimum(xi, 1.0)


def section_sum(p, theta, delta, side):
    """sum_k (y_k'' - mean)^2 (mm^2) per joint: ovalise, then move every
    spring beyond the chord at r - delta on `side` (+1 upper, -1 lower) onto
    it (Sec. 2.2, Fig. 5)."""
    xi = ovalisation(p, theta)[:, None]
    y = p.y[None, :] * (1 - xi)
    side = side[:, None]
    chord = (p.r - delta)[:, None]
    ys = side * y
    y = np.where(ys > chord, side * chord, y)
    return ((y - y.mean(axis=1, keepdims=True)) ** 2).sum(axis=1)


class JointEffects:
    """The truth's own joint effects; defaults are neutral.

    rate_factor: moments times (v / 1 mm/s)^n, given as the factor.
    yield_moment_Nmm, yield_hardening: elastic-plastic moment limit (isotropic
      hardening modulus as a fraction of the elastic tangent kb N r^2 / 2).
    hinge: fraction of each rotation increment past the buckle's onset
      (2 theta_b) that is plastic (0 <= hinge < 1).
    fracture_moment_Nmm, fracture_alpha: the joint breaks when its moment
      (or its angle) passes this; fracture_residual: the fraction of the
      moment a broken joint keeps. A broken joint's section no longer
      flattens (a crack, not a buckle): it bends on as a weakened spring."""

    def __init__(self, rate_factor=1.0, yield_moment_Nmm=np.inf, yield_hardening=0.02,
                 hinge=0.0, fracture_moment_Nmm=np.inf, fracture_alpha=np.inf,
                 fracture_residual=0.1):
        self.rate_factor = float(rate_factor)
        self.yield_moment = float(yield_moment_Nmm)
        self.yield_hardening = float(yield_hardening)
        self.hinge = float(hinge)
        self.fracture_moment = float(fracture_moment_Nmm)
        self.fracture_alpha = float(fracture_alpha)
        self.fracture_residual = float(fracture_residual)


class JointState:
    """Committed plastic state per joint: the largest flattening and its
    side, the largest |alpha|, the plastic rotation and its accumulated
    magnitude (hardening), broken or not."""

    def __init__(self, n):
        self.delta = np.zeros(n)
        self.side = np.ones(n)
        self.alpha_max = np.zeros(n)
        self.alpha_p = np.zeros(n)
        self.kappa = np.zeros(n)
        self.broken = np.zeros(n, dtype=bool)

    def copy(self):
        s = JointState(0)
        for k, v in self.__dict__.items():
            setattr(s, k, v.copy())
        return s


def moment(p, e, st, alpha):
    """Moment (N mm) of every joint at angles alpha given the committed state
    st, and the trial state that would be committed with it. Within one
    increment this is a function of alpha alone (the return mappings use the
    committed state), so the increment has a potential."""
    alpha = np.asarray(alpha, dtype=float)
    a = np.abs(alpha)
    theta = a / 2
    d_new = flattening(p, theta)
    # a broken joint is a crack, not a buckle: its section stays as it was
    grow = (d_new > st.delta) & ~st.broken
    delta = np.where(grow, d_new, st.delta)
    # the side is the compressed one at the moment delta last grew (docs/model.md)
    side = np.where(grow, np.where(alpha >= 0, 1.0, -1.0), st.side)
    J = section_sum(p, theta, delta, side)
    k = p.kb * J  # the joint's secant rotational stiffness, N mm / rad
    alpha_p = st.alpha_p.copy()
    kappa = st.kappa.copy()
    if e.hinge > 0:
        on = 2 * p.theta_b
        g = e.hinge * (np.maximum(a, on) - np.maximum(st.alpha_max, on))
        g = np.maximum(g, 0.0)
        alpha_p = alpha_p + g * np.sign(alpha)
    m = k * (alpha - alpha_p)
    if np.isfinite(e.yield_moment):
        H = e.yield_hardening * p.kb * p.N * p.r ** 2 / 2
        lim = e.yield_moment + H * kappa
        over = np.abs(m) - lim
        pl = over > 0
        if pl.any():
            dap = np.where(pl, over / (k + H), 0.0)
            sgn = np.sign(m)
            alpha_p = alpha_p + sgn * dap
            kappa = kappa + dap
            m = k * (alpha - alpha_p)
    m = m * e.rate_factor
    m = np.where(st.broken, m * e.fracture_residual, m)
    trial = JointState(0)
    trial.delta, trial.side = delta, side
    trial.alpha_max = np.maximum(st.alpha_max, a)
    trial.alpha_p, trial.kappa, trial.broken = alpha_p, kappa, st.broken.copy()
    return m, trial


def breaks(e, st, alpha, m):
    """The joint that breaks at this converged state: of those past the
    limit and not yet broken, the one furthest past it (one at a time: the
    symmetric pair at mid-span would otherwise break together, and the
    first break unloads the other)."""
    over = np.maximum(np.abs(m) / e.fracture_moment, np.abs(alpha) / e.fracture_alpha)
    over = np.where(st.broken, 0.0, over)
    out = np.zeros(len(over), dtype=bool)
    k = int(np.argmax(over))
    if over[k] > 1:
        out[k] = True
    return out
