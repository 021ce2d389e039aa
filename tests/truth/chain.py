"""A planar quasi-static chain: the paper's three-point bend (Sec. 2.3)
solved by equilibrium, not by dynamics.

A tube of length L is n rigid segments (default 7) of length S = L/n, each
with a position (x, y) and an angle phi in the vertical plane. Consecutive
segments are tied at their end faces by a stiff translational spring k_t =
E A / S (Eq. 15 with L = S; isotropic, as docs/model.md decides) and by the
joint's bending moment (joint.py: N springs at radius r, Eqs. 2-14). The
tube lies on two support cylinders at x = -span/2, +span/2 and is pressed at
mid-span by a plunger cylinder whose position is prescribed (displacement
control). Contacts (contact.py) are penalty springs in series with the
denting springs of Eq. 17; friction at the supports is optional Coulomb
stick-slip. Gravity acts on the segments (it only keeps the tube seated
once the plunger lets go).

Each increment of the plunger's travel is solved as the minimum of the
increment's potential with the plastic state committed at its start (every
law here is a function of the current configuration given that state): a
Newton iteration on the gradient with a Hessian whose negative eigenvalues
are turned positive and a line search on the directional derivative. A
converged state whose Hessian still has a negative eigenvalue is a saddle
(the symmetric hinge past the peak): the solver steps off it along that
eigenvector and minimises again, so the tube localises its kink in one
joint as a real tube does. When an equilibrium is lost at a limit point the
same minimisation slides to the next stable one at the same travel, which
is the force drop at constant displacement that a snap-through shows on a
displacement-controlled machine.
"""
import numpy as np

from . import contact as ct
from . import joint as jl

G = 9.81  # m/s^2


class Scene:
    """The test and the tube. Lengths mm, E in Pa, mass kg/m, kb N/m (the
    paper's units in `bending`, a dict with the keys of a tubedem model
    file: kb_N_m, p_ov_per_m2, theta_b_deg, b, theta_b2_deg, b2_rad)."""

    def __init__(self, D_mm, t_mm, E_Pa, mass_per_m_kg, span_mm, bending,
                 support_radius_mm=10.0, plunger_radius_mm=10.0, tube_length_mm=None,
                 n=7, N=20, effects=None, contact_stiffness_N_m=1e8, dent_factor=1.0,
                 dent_yield_N=np.inf, dent_ratio=1.0, mu_support=0.0, mu_plunger=0.4,
                 mu_support_kinetic=None, stick_stiffness_N_mm=None, gravity=True):
        self.D, self.t, self.E = float(D_mm), float(t_mm), float(E_Pa)
        self.r = self.D / 2
        self.mass_per_m = float(mass_per_m_kg)
        self.span = float(span_mm)
        self.Rs, self.Rp = float(support_radius_mm), float(plunger_radius_mm)
        self.L = float(tube_length_mm) if tube_length_mm else self.span + 2 * self.D
        self.n = int(n)
        self.S = self.L / self.n
        self.joint = jl.JointParams(D_mm=self.D, t_mm=self.t, S_mm=self.S, N=N, **bending)
        self.effects = effects or jl.JointEffects()
        A = np.pi * (self.r ** 2 - (self.r - self.t) ** 2)
        self.k_t = self.E * 1e-6 * A / self.S  # Eq. 15, N/mm
        k_r = ct.dent_stiffness(self.S, self.E, self.t, self.r) * dent_factor
        k_n = contact_stiffness_N_m * 1e-3
        self.support_law = ct.NormalLaw(k_n, k_r)
        self.plunger_law = ct.NormalLaw(k_n, k_r, dent_yield_N, dent_ratio)
        # Coulomb mu of the left and right supports and of the plunger. The
        # plunger's friction is on by default: by symmetry it carries no
        # force, but without it a chain of rigid segments slides sideways on
        # frictionless supports until the plunger sits on a joint (a load on
        # the middle of a rigid segment is where the chain is stiffest, so
        # under displacement control that position is unstable); a real
        # plunger holds the tube, and rolling (the hinge's tilt) is not slip.
        self.mu = np.array([mu_support, mu_support, mu_plunger], dtype=float)
        # kinetic mu while a contact slips (static mu above while it sticks)
        muk = mu_support if mu_support_kinetic is None else mu_support_kinetic
        if not 0 <= muk <= mu_support or mu_support < 0:
            raise ValueError("expected 0 <= mu_support_kinetic <= mu_support")
        self.mu_k = np.array([muk, muk, mu_plunger], dtype=float)
        # stick spring: as stiff as the normal contact, so that sticking is
        # a small elastic slip (microns) and not a second compliance
        self.k_s = float(stick_stiffness_N_mm) if stick_stiffness_N_mm else \
            self.support_law.k_el
        self.weight = self.mass_per_m * self.S * 1e-3 * G if gravity else 0.0  # N a segment
        # N/mm on the mean x: holds the frictionless tube's free slide (a
        # millimetre of slide costs 0.01 N, against bending forces of 10-1000 N)
        self.k_reg = 1e-2
        self.sag = 0.0  # the settled tube's drop at mid-span: travel 0 is first touch

    def cylinders(self, travel):
        """Centres and radii: left support, right support, plunger."""
        cx = np.array([-self.span / 2, self.span / 2, 0.0])
        cy = np.array([-(self.Rs + self.r), -(self.Rs + self.r),
                       self.r + self.Rp - self.sag - travel])
        R = np.array([self.Rs, self.Rs, self.Rp])
        return cx, cy, R


def scene_from_header(header, span_mm, bending, **kw):
    """A Scene from a measurement file's header (a dict of strings: tube,
    material, support and plunger radii, tube_length_mm) and a span."""
    num = lambda k, d=None: float(header[k]) if k in header else d
    return Scene(num("outer_diameter_mm"), num("wall_mm"), num("youngs_modulus_Pa"),
                 num("mass_per_m_kg"), span_mm, bending,
                 support_radius_mm=num("support_radius_mm"),
                 plunger_radius_mm=num("plunger_radius_mm"),
                 tube_length_mm=num("tube_length_mm"), **kw)


class State:
    """Committed state: configuration q (n x 3: x, y, phi), the joints'
    plastic state, the plunger dents per segment, the support friction
    (elastic slip, frozen tangent and lever, normal force) per support and
    segment."""

    def __init__(self, sc):
        n = sc.n
        q = np.zeros((n, 3))
        q[:, 0] = -sc.L / 2 + (np.arange(n) + 0.5) * sc.S
        self.q = q
        self.joints = jl.JointState(n - 1)
        self.dent = np.zeros(n)
        self.fr_ue = np.zeros((3, n))
        self.fr_on = np.zeros((3, n), dtype=bool)
        self.fr_t = np.zeros((3, n, 3))  # d(slip)/d(x, y, phi)
        self.fr_cap = np.zeros((3, n))
        self.fr_slip = np.zeros((3, n), dtype=bool)  # slipping at the increment's start

    def copy(self):
        s = State.__new__(State)
        for k, v in self.__dict__.items():
            setattr(s, k, v.copy())
        return s


class Chain:
    def __init__(self, scene):
        self.sc = scene

    # -- the increment's gradient -------------------------------------------
    def gradient(self, q, travel, st, out=None):
        """Gradient of the increment's potential (n x 3: N, N, N mm) at q,
        given the committed state st. With out (a dict) also the outputs
        of that configuration (forces, trial states)."""
        sc = self.sc
        n, half = sc.n, sc.S / 2
        x, y, phi = q[:, 0], q[:, 1], q[:, 2]
        c, s = np.cos(phi), np.sin(phi)
        g = np.zeros((n, 3))
        # joint translational springs between end of j and start of j+1
        bx, by = x[:-1] + half * c[:-1], y[:-1] + half * s[:-1]
        ax, ay = x[1:] - half * c[1:], y[1:] - half * s[1:]
        gx, gy = sc.k_t * (ax - bx), sc.k_t * (ay - by)
        g[1:, 0] += gx
        g[1:, 1] += gy
        g[:-1, 0] -= gx
        g[:-1, 1] -= gy
        # d a_{j+1} / d phi_{j+1} = half (sin, -cos); d b_j / d phi_j = half (-sin, cos)
        g[1:, 2] += half * (gx * s[1:] - gy * c[1:])
        g[:-1, 2] -= half * (-gx * s[:-1] + gy * c[:-1])
        # bending moments
        alpha = phi[1:] - phi[:-1]
        m, jtrial = jl.moment(sc.joint, sc.effects, st.joints, alpha)
        g[1:, 2] += m
        g[:-1, 2] -= m
        # contacts: every cylinder against every segment
        cx, cy, R = sc.cylinders(travel)
        h, ux, uy, lev = ct.circle_capsule(x[None, :], y[None, :], phi[None, :], half,
                                           cx[:, None], cy[:, None], R[:, None], sc.r)
        F = np.zeros_like(h)
        Fs, _ = sc.support_law.force(h[:2], 0.0)
        F[:2] = Fs
        Fp, dent_trial = sc.plunger_law.force(h[2], st.dent)
        F[2] = Fp
        F = np.where(h > 0, F, 0.0)
        g[:, 0] += (F * ux).sum(axis=0)
        g[:, 1] += (F * uy).sum(axis=0)
        g[:, 2] += (F * lev * (-s[None, :] * ux + c[None, :] * uy)).sum(axis=0)
        # friction: the slip since the increment's start along the frozen
        # tangent, capped by mu times the normal force committed at the
        # increment's start (the cap lags one increment); static mu for a
        # contact that stuck, kinetic mu for one that slipped
        ft = None
        if sc.mu.any() and st.fr_on.any():
            dq = q - st.q
            du = (st.fr_t * dq[None, :, :]).sum(axis=2)
            ft, ue = ct.coulomb(sc.k_s, st.fr_ue, du, self._cap(st))
            ft = np.where(st.fr_on, ft, 0.0)
            g += (ft[:, :, None] * st.fr_t).sum(axis=0)
        # gravity and the regulariser of the free slide
        g[:, 1] += sc.weight
        g[:, 0] += sc.k_reg * x.mean() / n
        if out is not None:
            out.update(moment=m, alpha=alpha, joints=jtrial, h=h, F=F, ux=ux, uy=uy, lev=lev,
                       dent=np.where(h[2] > 0, dent_trial, st.dent), ft=ft,
                       force=float((F[2] * uy[2]).sum()))
        return g

    def hessian(self, q, travel, st):
        """Hessian of the increment's potential (3n x 3n, segment-major:
        x, y, phi), analytic but for the joints' dM/dalpha (a central
        difference in one variable). Contacts contribute F'(h) grad h grad h^T
        + F hess h, a sticking friction spring k_s t t^T."""
        sc = self.sc
        n, half = sc.n, sc.S / 2
        x, y, phi = q[:, 0], q[:, 1], q[:, 2]
        c, s = np.cos(phi), np.sin(phi)
        H = np.zeros((n, 3, n, 3))
        # translational springs: g = a_{j+1} - b_j
        kt = sc.k_t
        bx, by = x[:-1] + half * c[:-1], y[:-1] + half * s[:-1]
        ax, ay = x[1:] - half * c[1:], y[1:] - half * s[1:]
        gx, gy = ax - bx, ay - by
        for j in range(n - 1):
            # d g / d (q_j, q_{j+1}): 2 x 6
            Jm = np.zeros((2, 6))
            Jm[:, 0:2] = -np.eye(2)
            Jm[:, 2] = -half * np.array([-s[j], c[j]])
            Jm[:, 3:5] = np.eye(2)
            Jm[:, 5] = half * np.array([s[j + 1], -c[j + 1]])
            B = kt * Jm.T @ Jm
            B[2, 2] += kt * half * (gx[j] * c[j] + gy[j] * s[j])
            B[5, 5] += kt * half * (gx[j] * c[j + 1] + gy[j] * s[j + 1])
            B = B.reshape(2, 3, 2, 3)
            for a_ in range(2):
                for b_ in range(2):
                    H[j + a_, :, j + b_, :] += B[a_, :, b_, :]
        # joints: dM/dalpha
        alpha = phi[1:] - phi[:-1]
        da = 1e-8
        mp, _ = jl.moment(sc.joint, sc.effects, st.joints, alpha + da)
        mm, _ = jl.moment(sc.joint, sc.effects, st.joints, alpha - da)
        kj = (mp - mm) / (2 * da)
        for j in range(n - 1):
            H[j, 2, j, 2] += kj[j]
            H[j + 1, 2, j + 1, 2] += kj[j]
            H[j, 2, j + 1, 2] -= kj[j]
            H[j + 1, 2, j, 2] -= kj[j]
        # contacts
        cx, cy, R = sc.cylinders(travel)
        for ci in range(3):
            law = sc.plunger_law if ci == 2 else sc.support_law
            for i in range(n):
                H[i, :, i, :] += self._contact_block(law, st.dent[i] if ci == 2 else 0.0,
                                                     x[i], y[i], c[i], s[i], half,
                                                     cx[ci], cy[ci], R[ci])
        # friction: sticking springs along the frozen slip gradients
        if sc.mu.any() and st.fr_on.any():
            dq = q - st.q
            du = (st.fr_t * dq[None, :, :]).sum(axis=2)
            trial = sc.k_s * (st.fr_ue + du)
            stick = st.fr_on & (np.abs(trial) < self._cap(st))
            for ci, i in zip(*np.nonzero(stick)):
                t = st.fr_t[ci, i]
                H[i, :, i, :] += sc.k_s * np.outer(t, t)
        H = H.reshape(3 * n, 3 * n)
        H[0::3, 0::3] += sc.k_reg / n ** 2
        return H

    def _cap(self, st):
        sc = self.sc
        return np.where(st.fr_slip, sc.mu_k[:, None], sc.mu[:, None]) * st.fr_cap

    def _contact_block(self, law, dp, px, py, c, s, half, cx, cy, R):
        """3 x 3 Hessian of one circle-capsule contact's potential."""
        sc = self.sc
        wx, wy = cx - px, cy - py
        ex, ey, nx, ny = c, s, -s, c
        lev = wx * ex + wy * ey
        if abs(lev) <= half:
            wn = wx * nx + wy * ny
            dist = abs(wn)
            sig = 1.0 if wn >= 0 else -1.0
            gh = np.array([sig * nx, sig * ny, sig * lev])
            hh = -sig * np.array([[0, 0, ex], [0, 0, ey], [ex, ey, -wn]])
        else:
            se = half if lev > 0 else -half
            dx, dy = wx - se * ex, wy - se * ey
            dist = np.hypot(dx, dy)
            u = np.array([dx, dy]) / dist
            dP = np.array([[1.0, 0.0, se * nx], [0.0, 1.0, se * ny]])
            gh = u @ dP  # h = R + r - |C - P|: grad h = u . dP/dq
            hr = dP.T @ (np.eye(2) - np.outer(u, u)) @ dP / dist
            hr[2, 2] += se * (u[0] * ex + u[1] * ey)
            hh = -hr
        h = R + sc.r - dist
        if h <= dp:
            return np.zeros((3, 3))
        F, _ = law.force(np.array(h), np.array(dp))
        dF = law.tangent(h, dp)
        return dF * np.outer(gh, gh) + float(F) * hh

    def hessian_fd(self, q, travel, st, g0):
        """Finite-difference Hessian (forward), three colours of segments
        perturbed at once: a segment's gradient depends on its neighbours
        only."""
        n = self.sc.n
        H = np.zeros((3 * n, 3 * n))
        # steps large against the gradient's round-off (k_t times positions of
        # 100 mm: 1e-9 N) and small against its curvature
        hsteps = (1e-5, 1e-5, 1e-5 / self.sc.S)
        for col in range(3):
            idx = np.arange(col, n, 3)
            for k in range(3):
                qp = q.copy()
                qp[idx, k] += hsteps[k]
                dg = (self.gradient(qp, travel, st) - g0) / hsteps[k]
                for i in idx:
                    lo, hi = max(i - 1, 0), min(i + 2, n)
                    H[3 * lo:3 * hi, 3 * i + k] = dg[lo:hi].ravel()
        return 0.5 * (H + H.T)

    # -- one increment --------------------------------------------------------
    def solve(self, q0, travel, st, tol=1e-6, maxit=400):
        """Minimise the increment's potential from q0. Returns (q, iterations)."""
        q = q0.copy()
        n = self.sc.n
        escapes = 0
        it = 0
        while it < maxit:
            it += 1
            g = self.gradient(q, travel, st)
            gn = np.abs(g).max()
            H = self.hessian(q, travel, st)
            lam, V = np.linalg.eigh(H)
            lmax = np.abs(lam).max()
            if gn < tol:
                # converged: a saddle is stepped off along its negative mode
                if lam[0] < -1e-9 * lmax and escapes < 20:
                    escapes += 1
                    v = V[:, 0].reshape(n, 3)
                    step = 1e-4 / max(np.abs(v[:, :2]).max(), 1e-12)
                    if (self.gradient(q + step * v, travel, st) * v).sum() > 0:
                        step = -step
                    q = q + step * v
                    continue
                return q, it
            floor = 1e-10 * lmax
            w = V.T @ g.ravel()
            p = -(V @ (w / np.maximum(np.abs(lam), floor))).reshape(n, 3)
            if lam[0] < -1e-9 * lmax and it % 5 == 0:
                # negative curvature that the gradient hardly sees (a saddle
                # approached along its stable directions): a step along it
                v = V[:, 0].reshape(n, 3)
                v = v * (1e-3 / max(np.abs(v[:, :2]).max(), 1e-12))
                p = p + (v if (g * v).sum() <= 0 else -v)
            # trust cap: at most 0.5 mm or 0.05 rad a step
            scale = max(np.abs(p[:, :2]).max() / 0.5, np.abs(p[:, 2]).max() / 0.05, 1.0)
            p /= scale
            q = self._line(q, p, g, travel, st)
        raise RuntimeError("chain: no equilibrium at travel %.4f mm (|g| %.3g)" % (travel, gn))

    def _line(self, q, p, g, travel, st):
        d0 = (g * p).sum()
        if d0 >= 0:  # not a descent direction (round-off): steepest descent
            p = -g / max(np.abs(g).max(), 1e-300) * 1e-6
            d0 = (g * p).sum()
        d1 = (self.gradient(q + p, travel, st) * p).sum()
        if d1 <= abs(d0):
            return q + p
        lo, hi, dlo, dhi = 0.0, 1.0, d0, d1
        for _ in range(40):  # regula falsi on the directional derivative
            s = lo + (hi - lo) * dlo / (dlo - dhi)
            s = min(max(s, lo + 0.05 * (hi - lo)), hi - 0.05 * (hi - lo))
            ds = (self.gradient(q + s * p, travel, st) * p).sum()
            if abs(ds) <= 0.5 * abs(d0):
                return q + s * p
            if ds < 0:
                lo, dlo = s, ds
            else:
                hi, dhi = s, ds
        return q + lo * p

    def commit(self, q, travel, st):
        """The state after a converged increment, and its outputs."""
        out = {}
        self.gradient(q, travel, st, out)
        new = st.copy()
        new.q = q.copy()
        new.joints = out["joints"]
        new.dent = out["dent"]
        sc = self.sc
        if sc.mu.any():
            h, ux, uy, lev, F = out["h"], out["ux"], out["uy"], out["lev"], out["F"]
            if out["ft"] is not None:
                new.fr_ue = np.where(st.fr_on, out["ft"] / sc.k_s, 0.0)
            on = h > 0
            new.fr_ue = np.where(on & st.fr_on, new.fr_ue, 0.0)
            new.fr_on = on
            # tangent t = (-uy, ux); the contact point Q = axis point + r u;
            # the slip of the tube's material point there per (dx, dy, dphi)
            phi = q[:, 2][None, :]
            px = lev * np.cos(phi) + sc.r * ux
            py = lev * np.sin(phi) + sc.r * uy
            tx, ty = -uy, ux
            new.fr_t = np.stack([tx, ty, -py * tx + px * ty], axis=2)
            new.fr_cap = np.where(on, F, 0.0)
            if out["ft"] is not None:
                new.fr_slip = on & st.fr_on & (np.abs(out["ft"]) >= self._cap(st) * (1 - 1e-9)) \
                    & (self._cap(st) > 0)
            else:
                new.fr_slip = np.zeros_like(on)
        return new, out


class Curve:
    """travel (mm) and plunger force (N) per solved increment, with the
    increments at which a snap (force drop at constant travel) or a
    fracture happened, and the joints' final state."""

    def __init__(self):
        self.travel, self.force, self.deflection = [], [], []
        self.events = []  # (travel, kind, detail)
        self.joints = None
        self.peak_moment = 0.0  # the largest joint moment at the peak force, N m
        self.peak_alpha = 0.0  # and the largest joint angle there, rad
        self.on_state = None

    def arrays(self):
        return np.array(self.travel), np.array(self.force)


def run(scene, path, step=0.02, on_step=None, stop_after_drop=False, on_state=None):
    """Solve the test along a plunger path: a sequence of travels (mm) to
    pass through in order, starting at 0 (e.g. [0, 8, 0] loads to 8 mm and
    unloads). Travel 0 is first touch of the tube settled under its weight.
    The curve has a point every `step` mm or closer; a snap-through is
    located by bisection to 1/64 of a step and recorded as two points (the
    last state of the lost branch, the new one), a fracture as two points
    at one travel. Unloading ends early once the plunger has been free of
    the tube for 0.1 mm. stop_after_drop: stop loading once the force has
    fallen below half its peak (for sizing a test). on_state(travel, outputs)
    is called with every recorded point's outputs (moments, angles, ...)."""
    ch = Chain(scene)
    st = State(scene)
    scene.sag = 0.0
    q, _ = ch.solve(st.q, -1.0, st)  # settle with the plunger clear
    st, out = ch.commit(q, -1.0, st)
    scene.sag = -q[scene.n // 2, 1]
    q, _ = ch.solve(st.q, path[0], st)
    st, out = _commit_fracture(ch, q, path[0], st, None)
    cv = Curve()
    cv.on_state = on_state
    _record(cv, scene, st, path[0], out)
    prev = None
    u = path[0]
    for target in path[1:]:
        loading = target > u
        nseg = max(1, int(np.ceil(abs(target - u) / step - 1e-9)))
        free_from = None
        grid = list(np.linspace(u, target, nseg + 1)[1:])
        un = u
        while grid:
            un = grid.pop(0)
            guess = st.q
            if prev is not None and np.abs(st.q - prev)[:, :2].max() < 0.5:
                guess = st.q + (st.q - prev) * min(abs(un - cv.travel[-1]) / max(
                    abs(cv.travel[-1] - (cv.travel[-2] if len(cv.travel) > 1 else 0)), 1e-12), 1.0)
            q, _ = ch.solve(guess, un, st)
            before = cv.force[-1]
            new, out = _commit_fracture(ch, q, un, st, cv)
            drop = before - out["force"] > max(0.1 * abs(before), 1.0)
            if loading and drop and not any(e[0] == un and e[1] == "fracture" for e in cv.events):
                # a snap: find where the branch is lost, record both states there
                lo_u, lo_st = cv.travel[-1], st
                hi_u = un
                for _ in range(6):
                    mid = 0.5 * (lo_u + hi_u)
                    qm, _ = ch.solve(lo_st.q, mid, lo_st)
                    stm, outm = ch.commit(qm, mid, lo_st)
                    if cv.force[-1] - outm["force"] > max(0.1 * abs(cv.force[-1]), 1.0):
                        hi_u = mid
                    else:
                        lo_u, lo_st = mid, stm
                        _record(cv, scene, stm, mid, outm)
                qh, _ = ch.solve(lo_st.q, hi_u, lo_st)
                new, out = _commit_fracture(ch, qh, hi_u, lo_st, cv)
                cv.events.append((hi_u, "snap", cv.force[-1] - out["force"]))
                if hi_u < un:
                    grid.insert(0, un)
                un = hi_u
                st = lo_st
            prev = st.q
            st = new
            _record(cv, scene, st, un, out)
            if on_step:
                on_step(un, out["force"])
            if loading and stop_after_drop and out["force"] < 0.5 * max(cv.force):
                break
            if not loading:
                if out["force"] > 0:
                    free_from = None
                elif free_from is None:
                    free_from = un
                elif free_from - un >= 0.1:
                    break
        u = un
        if stop_after_drop:
            break
    cv.joints = st.joints
    return cv


def _commit_fracture(ch, q, u, st, cv):
    """Commit; if a joint breaks at the converged state, record that state,
    mark the joint and solve again at the same travel (the force drops at
    constant displacement)."""
    new, out = ch.commit(q, u, st)
    e = ch.sc.effects
    br = jl.breaks(e, st.joints, out["alpha"], out["moment"])
    while br.any():
        if cv is not None:
            _record(cv, ch.sc, new, u, out)
            for j in np.nonzero(br)[0]:
                cv.events.append((u, "fracture", int(j)))
        st = st.copy()
        st.joints.broken = st.joints.broken | br
        q, _ = ch.solve(q, u, st)
        new, out = ch.commit(q, u, st)
        br = jl.breaks(e, st.joints, out["alpha"], out["moment"])
    return new, out


def _record(cv, sc, st, u, out):
    if cv.on_state:
        cv.on_state(u, out)
    if not cv.force or out["force"] > max(cv.force):
        cv.peak_moment = float(np.abs(out["moment"]).max()) * 1e-3  # N m
        cv.peak_alpha = float(np.abs(out["alpha"]).max())
    cv.travel.append(u)
    cv.force.append(out["force"])
    mid = sc.n // 2
    cv.deflection.append(-st.q[mid, 1])
