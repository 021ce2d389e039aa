"""Contacts of the planar truth: a cylinder (support or plunger, a circle in
the plane) against a tube segment (a capsule of radius r about its axis).

Normal: a stiff penalty spring k_n (the steel parts) in series with the
segment's radial denting spring of Eq. 17, k_r = S E (t/r)^3 / (12 (pi/4 -
2/pi)) with L = S (docs/model.md), times a factor (1: Eq. 17; inf: rigid
tube wall; other values stiffer or softer). Optionally the dent yields
plastically past a force F_y, its tangent then a fraction `ratio` of k_r,
and keeps its plastic part (a permanent dent) on unloading.

Tangential: Coulomb friction as a stick spring k_s of committed elastic
slip, capped at mu F_n (true stick-slip, not viscous); the chain takes the
static mu for a contact that stuck and the kinetic one for a contact that
slipped at the start of an increment.

Units: mm, N, N/mm.
"""
import numpy as np


def dent_stiffness(S_mm, E_Pa, t_mm, r_mm):
    """Eq. 17 for one segment (L = S): N/mm."""
    return S_mm * E_Pa * 1e-6 * (t_mm / r_mm) ** 3 / (12 * (np.pi / 4 - 2 / np.pi))


class NormalLaw:
    """Force of an overlap h (mm) given the committed plastic dent dp (mm)."""

    def __init__(self, k_n, k_r, yield_force=np.inf, ratio=1.0):
        self.k_n = float(k_n)
        self.k_r = float(k_r)
        self.yield_force = float(yield_force)
        self.ratio = float(ratio)
        self.k_el = 1.0 / (1.0 / self.k_n + (0.0 if np.isinf(self.k_r) else 1.0 / self.k_r))
        if np.isfinite(self.yield_force):
            if not (0 < self.ratio < 1) or np.isinf(self.k_r):
                raise ValueError("plastic dent: expected 0 < ratio < 1 and a finite k_r")
            # hardening spring H in series with k_r gives the tangent ratio k_r
            self.H = self.ratio * self.k_r / (1 - self.ratio)

    def tangent(self, h, dp):
        """dF/dh at overlap h > dp (scalar)."""
        if np.isinf(self.yield_force):
            return self.k_el
        F = self.k_el * (h - dp)
        if F > self.yield_force + self.H * dp:
            return 1.0 / (1 / self.k_n + 1 / self.k_r + 1 / self.H)
        return self.k_el

    def force(self, h, dp):
        """(F, dp_trial): F >= 0 in N."""
        F = self.k_el * np.maximum(h - dp, 0.0)
        if np.isinf(self.yield_force):
            return F, dp
        lim = self.yield_force + self.H * dp
        pl = F > lim
        Fp = (h + self.yield_force / self.H) / (1 / self.k_n + 1 / self.k_r + 1 / self.H)
        F = np.where(pl, Fp, F)
        dp_new = np.where(pl, np.maximum(dp, (Fp - self.yield_force) / self.H), dp)
        return F, dp_new


def circle_capsule(px, py, phi, half, cx, cy, R, r):
    """Overlap of a circle (centre cx, cy, radius R) with capsules (centres
    px, py, angles phi, half-lengths half, radius r), broadcast over any
    shapes. Returns h (overlap, mm; > 0 in contact), the unit vector u from
    the axis point to the circle's centre, and the lever s of the axis point
    from the capsule's centre along its axis (mm)."""
    ex, ey = np.cos(phi), np.sin(phi)
    dx, dy = cx - px, cy - py
    s = np.clip(dx * ex + dy * ey, -half, half)
    vx, vy = dx - s * ex, dy - s * ey
    dist = np.hypot(vx, vy)
    dist = np.where(dist > 0, dist, 1e-300)
    return R + r - dist, vx / dist, vy / dist, s


def coulomb(k_s, u_e0, du, cap):
    """Tangential force of a stick spring with committed elastic slip u_e0
    after a slip increment du, capped at cap = mu F_n (>= 0). Returns the
    force and the elastic slip to commit."""
    ft = k_s * (u_e0 + du)
    ft = np.clip(ft, -cap, cap)
    return ft, ft / k_s
