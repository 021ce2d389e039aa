#!/usr/bin/env python3
"""Checks of the blind suite's rig (tests/truth/rig.py) on curves whose
record is known in closed form: what the machine writes must be the rig's
equations, or every case built with it would hide something else.

  - compliance: a linear tube F = k u behind a load train c records
    F = k d / (1 + k c) at crosshead d (to 1e-9 N: linear interpolation of
    a linear curve is exact);
  - seating gap g: zero force up to d = g, then k (d - g);
  - soft seating: d = u + g F / (F + F_s) along the record;
  - preload P0: the record starts at (0, P0);
  - a snap (a drop at constant travel) behind a compliance stays a drop
    within one sample of the crosshead;
  - time: crosshead / rate on loading, (2 d_max - d) / rate after the turn;
  - noise: white noise's deviation within 8 % of sigma over 4000 samples
    (the estimate's relative spread is 1/sqrt(2n) = 1.1 %), lag-one
    autocorrelation below 0.1; filtered noise with the same deviation and
    a lag-one autocorrelation above 0.5 (a low-pass at 0.2 of Nyquist);
  - quantisation: every force a multiple of the resolution.
Needs numpy and scipy, not the tubedem program."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from truth import rig  # noqa: E402

K = 20.0  # N/mm
fails = []


def check(name, ok, detail):
    print("%-44s %s  %s" % (name, "ok" if ok else "FAIL", detail))
    if not ok:
        fails.append(name)


def linear(umax=5.0, n=501):
    u = np.linspace(0, umax, n)
    return u, K * u


rng = np.random.default_rng(3)
u, F = linear()
c = 0.01  # mm/N
t, d, f = rig.Rig(compliance_mm_per_N=c, sample_dd_mm=0.01).apply(u, F, 1.0, rng)
err = np.abs(f - K * d / (1 + K * c)).max()
check("compliance: F = k d / (1 + k c)", err < 1e-9, "max error %.2g N" % err)

g = 0.3
t, d, f = rig.Rig(seating_mm=g, seating_kind="gap", sample_dd_mm=0.01).apply(u, F, 1.0, rng)
pre = f[d <= g + 1e-12]
post = d > g + 1e-9
err = max(np.abs(pre).max(), np.abs(f[post] - K * (d[post] - g)).max())
check("seating gap: zero to g, then k (d - g)", err < 1e-9, "max error %.2g N" % err)

Fs = 5.0
t, d, f = rig.Rig(seating_mm=g, seating_kind="soft", seating_force_N=Fs,
                  sample_dd_mm=0.01).apply(u, F, 1.0, rng)
# invert u = F / K: d = F / K + g F / (F + Fs); check on the record
err = np.abs(d - (f / K + g * f / (f + Fs))).max()
check("soft seating: d = u + g F / (F + F_s)", err < 2e-4,
      "max error %.2g mm (interpolation across 0.01 mm)" % err)

P0 = 3.0
t, d, f = rig.Rig(preload_N=P0, sample_dd_mm=0.01).apply(u, F, 1.0, rng)
check("preload: the record starts at (0, P0)", d[0] == 0 and abs(f[0] - P0) < 1e-9
      and abs(f[1] - (P0 + K * d[1])) < 1e-9, "first samples (%.3g, %.4g)" % (d[0], f[0]))

# a snap: 100 N to 10 N at u = 5, then rising again
u2 = np.concatenate([np.linspace(0, 5, 251), [5.0], np.linspace(5.02, 8, 150)])
F2 = np.concatenate([K * np.linspace(0, 5, 251), [10.0], 10 + 2 * (np.linspace(5.02, 8, 150) - 5)])
t, d, f = rig.Rig(compliance_mm_per_N=c, sample_dd_mm=0.01).apply(u2, F2, 1.0, rng)
big = np.nonzero(np.diff(f) < -50)[0]
dstar = 5 + c * 100
check("snap behind a compliance: one drop at d*", len(big) == 1 and
      abs(d[big[0]] - dstar) <= 0.01 + 1e-9, "drop at %s mm, expected %.3f" %
      (d[big] if len(big) else "none", dstar))

uu = np.concatenate([np.linspace(0, 4, 201), np.linspace(4, 0, 201)[1:]])
ff = K * np.where(np.arange(len(uu)) < 201, uu, uu)
t, d, f = rig.Rig(sample_dt_s=0.1, unload_to_mm=0.0).apply(uu, ff, 0.5, rng)
k = int(np.argmax(d))
err = max(np.abs(t[:k + 1] - d[:k + 1] / 0.5).max(), np.abs(t[k:] - (2 * d[k] - d[k:]) / 0.5).max())
check("time along the crosshead, loading and back", err < 1e-9, "max error %.2g s" % err)

flat_u = np.linspace(0, 40, 4001)
flat_F = np.full_like(flat_u, 100.0)
flat_F[0] = 0.0
for kind, lo, hi in (("white", -0.1, 0.1), ("filtered", 0.5, 1.0)):
    t, d, f = rig.Rig(noise_N=0.5, noise_kind=kind, filter_cutoff=0.2,
                      sample_dd_mm=0.01).apply(flat_u, flat_F, 1.0, np.random.default_rng(5))
    e = f[100:] - 100.0
    sd = e.std()
    rho = np.corrcoef(e[:-1], e[1:])[0, 1]
    check("%s noise: deviation, lag-one autocorrelation" % kind,
          abs(sd / 0.5 - 1) < 0.08 and lo < rho < hi, "sd %.3f N, rho %.2f" % (sd, rho))

t, d, f = rig.Rig(noise_N=0.5, resolution_N=0.05, sample_dd_mm=0.01).apply(u, F, 1.0, rng)
err = np.abs(f / 0.05 - np.round(f / 0.05)).max()
check("quantisation to the resolution", err < 1e-9, "max off-grid %.2g of a step" % err)

if fails:
    print("FAILED:", ", ".join(fails))
    sys.exit(1)
print("rig checks passed")
