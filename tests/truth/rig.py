"""What a test rig and a testing machine do to a tube's curve, applied
afterwards to a curve of plunger travel u and force F (a truth's, or
`tubedem bend`'s), as the machine would record it.

In order:
  seating     the tube settles before it carries load: an extra crosshead
              displacement s(F_max) taken up once (it stays on unloading).
              kind "gap": s = g for any force (zero force over the first g
              mm, then the curve); kind "soft": s = g F/(F + F_s), a toe
              whose compliance g/F_s at zero force falls as the load grows.
  compliance  the load train deforms in series: crosshead = travel + c F.
  preload     the machine zeroes its displacement once the force reaches
              P0, so the record starts at (0, P0).
  sampling    the crosshead moves at the test's rate (loading to the
              largest displacement, then back); a sample every dt seconds
              (an Instron export: 10 Hz) or every dd mm of crosshead.
  filter      a real machine's signal passes an anti-aliasing low-pass
              (second-order Butterworth at a cut-off below the sampling
              rate): applied to the force signal (it lags and rounds the
              drops) and to the noise.
  noise       white or low-pass filtered Gaussian noise of standard
              deviation sigma, and quantisation to a resolution.

A snap-through (the force drops at constant travel) stays a drop at
constant crosshead: states that the crosshead would have to move back to
reach (the load train's spring-back, c times the drop) are skipped.
"""
import numpy as np
from scipy import signal


class Rig:
    def __init__(self, seating_mm=0.0, seating_kind="gap", seating_force_N=5.0,
                 compliance_mm_per_N=0.0, preload_N=0.0, sample_dt_s=None, sample_dd_mm=None,
                 filter_cutoff=None, filter_signal=False, noise_N=0.0, noise_kind="white",
                 resolution_N=0.0, unload_to_mm=None):
        self.seating = float(seating_mm)
        self.seating_kind = seating_kind
        self.seating_force = float(seating_force_N)
        self.compliance = float(compliance_mm_per_N)
        self.preload = float(preload_N)
        self.dt = sample_dt_s
        self.dd = sample_dd_mm
        if (self.dt is None) == (self.dd is None):
            raise ValueError("rig: give exactly one of sample_dt_s and sample_dd_mm")
        self.cutoff = filter_cutoff  # fraction of the Nyquist frequency
        self.filter_signal = bool(filter_signal)
        self.noise = float(noise_N)
        self.noise_kind = noise_kind
        self.resolution = float(resolution_N)
        self.unload_to = unload_to_mm

    def _seat(self, fmax):
        if self.seating <= 0:
            return np.zeros_like(fmax)
        if self.seating_kind == "gap":
            return np.where(fmax > 0, self.seating, 0.0)
        if self.seating_kind == "soft":
            return self.seating * fmax / (fmax + self.seating_force)
        raise ValueError("rig: seating kind %r" % self.seating_kind)

    def crosshead(self, u, F):
        """Crosshead displacement along the truth's path (travel u, force F)."""
        fmax = np.maximum.accumulate(np.maximum(F, 0.0))
        d = u + self._seat(fmax) + self.compliance * F
        if self.seating > 0 and self.seating_kind == "gap":
            # the gap: the crosshead moves g before the tube takes load
            k = int(np.argmax(F > 0))
            d = np.concatenate([d[:k], [self.seating], d[k:]])
            F = np.concatenate([F[:k], [0.0], F[k:]])
        return d, F

    def apply(self, u, F, rate_mm_s, rng):
        """(time s, displacement mm, force N) as the machine records them."""
        u, F = np.asarray(u, float), np.asarray(F, float)
        d, F = self.crosshead(u, F)
        k = int(np.argmax(d))
        # reachable states: loading keeps the running maximum of the
        # crosshead, unloading the running minimum after the turn
        ld, lf = _monotone(d[:k + 1], F[:k + 1], +1)
        ud, uf = _monotone(d[k:], F[k:], -1)
        dmax = ld[-1]
        dend = self.unload_to if self.unload_to is not None else (ud[-1] if k < len(d) - 1
                                                                  else dmax)
        unload = dend < dmax - 1e-9
        # the machine's crosshead in time (or by steps)
        if self.dt is not None:
            step = rate_mm_s * self.dt
        else:
            step = self.dd
        nl = int(np.floor(dmax / step + 1e-9))
        dl = step * np.arange(nl + 1)
        if dl[-1] < dmax - 1e-9:
            dl = np.append(dl, dmax)
        fl = _lookup(ld, lf, dl, +1)
        if unload:
            nu = int(np.floor((dmax - dend) / step + 1e-9))
            du = dmax - step * np.arange(1, nu + 1)
            fu = _lookup(ud[::-1], uf[::-1], du, -1)
            dd = np.concatenate([dl, du])
            ff = np.concatenate([fl, fu])
        else:
            dd, ff = dl, fl
        path = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(dd)))])
        t = path / rate_mm_s
        # preload: zero the displacement where the force first reaches P0
        if self.preload > 0:
            i0 = int(np.argmax(ff >= self.preload))
            d0 = np.interp(self.preload, ff[:i0 + 1], dd[:i0 + 1]) if i0 > 0 else dd[0]
            keep = np.arange(len(dd)) >= i0
            dd, ff, t = dd[keep] - d0, ff[keep], t[keep]
            t = t - t[0]
            dd[0] = max(dd[0], 0.0)
        # the machine's filter and noise
        if self.filter_signal and self.cutoff:
            b, a = signal.butter(2, self.cutoff)
            zi = signal.lfilter_zi(b, a) * ff[0]
            ff, _ = signal.lfilter(b, a, ff, zi=zi)
        if self.noise > 0:
            w = rng.standard_normal(len(ff) + 200)
            if self.noise_kind == "filtered":
                b, a = signal.butter(2, self.cutoff or 0.2)
                w = signal.lfilter(b, a, w)
                w = w / w[200:].std()
            elif self.noise_kind != "white":
                raise ValueError("rig: noise kind %r" % self.noise_kind)
            ff = ff + self.noise * w[200:]
        if self.resolution > 0:
            ff = np.round(ff / self.resolution) * self.resolution
        return t, dd, ff


def _monotone(d, F, sign):
    """The states in path order that the crosshead reaches moving one way:
    those not behind the furthest reached so far. Where the path comes back
    past that furthest point after a stretch behind it (a drop with the
    load train springing back), the state there is interpolated in, so the
    drop stays at one crosshead position."""
    od, of = [], []
    best = -np.inf
    x = sign * d
    for i in range(len(d)):
        if x[i] >= best:
            if i > 0 and x[i - 1] < best < x[i]:
                w = (best - x[i - 1]) / (x[i] - x[i - 1])
                od.append(sign * best)
                of.append(F[i - 1] + w * (F[i] - F[i - 1]))
            od.append(d[i])
            of.append(F[i])
            best = x[i]
    return np.array(od), np.array(of)


def _lookup(d, F, x, sign):
    """F at crosshead x on a monotone path (d increasing for sign +1 after
    the caller's reversal); at a repeated d (a drop) the later state wins."""
    k = np.searchsorted(d, x, side="right") - 1
    k = np.clip(k, 0, len(d) - 1)
    k1 = np.minimum(k + 1, len(d) - 1)
    span = d[k1] - d[k]
    w = np.where(span > 0, (x - d[k]) / np.where(span > 0, span, 1.0), 0.0)
    w = np.clip(w, 0.0, 1.0)
    out = F[k] + w * (F[k1] - F[k])
    out = np.where(x > d[-1], F[-1] if sign > 0 else 0.0, out)
    out = np.where(x < d[0], 0.0 if sign < 0 else F[0], out)
    return out
