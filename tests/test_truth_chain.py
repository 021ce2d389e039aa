#!/usr/bin/env python3
# ctest-labels: long physics
"""Cross-check of the planar truth (tests/truth/chain.py) against tubedem's
own simulation of the paper's test at its 1 mm/s and true inertia
(`tubedem bend --true-inertia`), with tubedem's conventions (docs/model.md)
and no effect: four Table 2 configurations, copper and PVC, spans 200 and
300 mm, loading past the snap-through and unloading to zero.

Both are the same model written twice (a 3-D explicit dynamic simulation in
C, a planar equilibrium solver in numpy), so they must agree where the test
is quasi-static: the peak, the rise before it, the collapsed tube's
reloading and its unloading. They differ by construction in the snap itself
(the drop at constant travel is instant in the truth and takes the tube's
fall in the dynamic run, with ringing after it), so the comparison leaves
out 0.3 mm after the later of the two drops.

Tolerances, from what each solver resolves (the figures of one run are in
tests/truth/README.md):
  peak force       0.5 % (the truth's 0.02 mm steps at a curvature of the
                   peak of about 30 N/mm^2 miss it by < 0.01 N; the dynamic
                   run's kinetic energy at 1 mm/s is < 1e-4 of the work)
  peak travel      0.06 mm (tubedem samples every 0.04 mm, the truth every
                   0.02 mm: one sample of each)
  rise RMS         0.5 % of the peak
  snap travel      0.12 mm (the force falls to half its peak instantly in
                   the truth; the dynamic run's tube takes its fall, 30 to
                   70 ms at 1 mm/s in these four, 0.03 to 0.07 mm of travel)
  collapsed and    3 % of the peak each: the collapsed tube is carried by
  unloading RMS    a fully flattened joint whose moment is a small
                   difference of springs (localised in one joint in the
                   truth; see README.md for where the dynamic run puts it)

Run: python3 tests/test_truth_chain.py [LABEL ...] (TUBEDEM_BUILD_DIR names
the build with the tubedem program)."""
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from truth import chain, measurement, paper  # noqa: E402

BUILD = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(HERE, "..", "build", "release"))
EXE = os.path.join(BUILD, "tubedem")

CONFIGS = [("Cu200-12.9", 8.0), ("Cu300-13.4", 13.0), ("PVC200-10.7", 6.0), ("PVC300-10.7", 8.0)]
TOL = dict(peak_rel=0.005, peak_travel=0.06, rise_rel=0.005, snap_travel=0.12,
           collapsed_rel=0.03, unload_rel=0.03)


def branches(d, F):
    k = int(np.argmax(d))
    return (d[:k + 1], F[:k + 1]), (d[k:], F[k:])


def snap(d, F):
    """Travel of the peak, the peak, and the first travel past the peak at
    which the force is below half of it."""
    i = int(np.argmax(F))
    j = i + int(np.argmax(F[i:] < 0.5 * F[i])) if (F[i:] < 0.5 * F[i]).any() else len(F) - 1
    return d[i], F[i], d[j]


def compare(dt, Ft, dc, Fc):
    """Figures of tubedem's curve (dt, Ft) against the truth's (dc, Fc)."""
    (lt, Lt), (ut, Ut) = branches(dt, Ft)
    (lc, Lc), (uc, Uc) = branches(dc, Fc)
    pt, Pt, st = snap(lt, Lt)
    pc, Pc, sc_ = snap(lc, Lc)
    out = dict(peak_tubedem=Pt, peak_truth=Pc, peak_rel=abs(Pt - Pc) / Pt,
               peak_travel=abs(pt - pc), snap_tubedem=st, snap_truth=sc_,
               snap_travel=abs(st - sc_))
    rise = lt < min(st, sc_) - 0.1
    out["rise_rel"] = np.sqrt(np.mean((Lt[rise] - np.interp(lt[rise], lc, Lc)) ** 2)) / Pt
    post = lt > max(st, sc_) + 0.3
    out["collapsed_rel"] = (np.sqrt(np.mean((Lt[post] - np.interp(lt[post], lc, Lc)) ** 2)) / Pt
                            if post.any() else 0.0)
    # unloading: the truth's branch reversed so that travel increases
    on = ut > 0
    ur = np.interp(ut[on], uc[::-1], Uc[::-1])
    out["unload_rel"] = np.sqrt(np.mean((Ut[on] - ur) ** 2)) / Pt
    out["collapsed_tubedem"] = float(Lt[-1])
    out["collapsed_truth"] = float(np.interp(lt[-1], lc, Lc))
    return out


def run_one(label, travel, tmp):
    idx = [r[0] for r in paper.TABLE2].index(label)
    _, _, span, params = paper.TABLE2[idx]
    path = os.path.join(tmp, label + ".csv")
    t0 = time.time()
    subprocess.run([EXE, "bend", "--table2", str(idx), "--span", str(span), "--travel",
                    str(travel), "--unload", "0", "--true-inertia", "--quiet", "-o", path],
                   check=True, timeout=900)
    t_tubedem = time.time() - t0
    m = measurement.read(path)
    t = m.tests[0]
    t0 = time.time()
    cv = chain.run(chain.scene_from_header(m.header, span, params), [0.0, travel, 0.0])
    t_truth = time.time() - t0
    dc, Fc = cv.arrays()
    r = compare(t.displacement, t.force, dc, Fc)
    r.update(t_tubedem=t_tubedem, t_truth=t_truth)
    return r


def linear_compliance(sc):
    """The chain's initial compliance under the plunger by virtual work, mm/N:
    joints (unit-load moment m_j = (span/2 - |x_j|)/2 at each joint between
    the supports, stiffness kb N r^2/2), the joints' shear springs (shear
    1/2 at each), the plunger's dent and half a support's."""
    k_rot = sc.joint.kb * sc.joint.N * sc.r ** 2 / 2
    xj = -sc.L / 2 + sc.S * np.arange(1, sc.n)
    inside = np.abs(xj) < sc.span / 2
    m = (sc.span / 2 - np.abs(xj[inside])) / 2
    k_c = sc.plunger_law.k_el
    return (m ** 2).sum() / k_rot + inside.sum() / (4 * sc.k_t) + 1.5 / k_c


def check_truth_alone():
    """Facts of the truth that need no tubedem: its initial slope is the
    rigid-segment chain's by virtual work (to 0.3 %: what remains is the
    geometric stiffening of 0.2 mm of travel and the weight's sag), with
    Eq. 17 denting and with rigid contacts; and its analytic Hessian is the
    finite-difference one (to 1e-6 of its largest entry; forward
    differences of 1e-5 mm leave about 1e-8)."""
    fails = []
    _, tube, span, params = paper.table2("PVC200-10.7")
    tb = paper.TUBES[tube]
    mass = tb["rho"] * np.pi * ((tb["D"] / 2) ** 2 - (tb["D"] / 2 - tb["t"]) ** 2) * 1e-6
    for factor in (1.0, np.inf):
        sc = chain.Scene(tb["D"], tb["t"], tb["E"], mass, span, params, dent_factor=factor)
        cv = chain.run(sc, [0.0, 0.2], step=0.05)
        u, F = cv.arrays()
        slope, expect = F[-1] / u[-1], 1.0 / linear_compliance(sc)
        print("initial slope, dent factor %s: %.3f N/mm, virtual work %.3f N/mm (%.3f%%)"
              % (factor, slope, expect, 100 * (slope / expect - 1)))
        if abs(slope / expect - 1) > 0.003:
            fails.append("initial slope with dent factor %s: %.4g against %.4g"
                         % (factor, slope, expect))
    sc = chain.Scene(tb["D"], tb["t"], tb["E"], mass, span, params, mu_support=0.3)
    ch = chain.Chain(sc)
    seen = []
    commit = ch.commit
    ch.commit = lambda q, u, st: seen.append((q.copy(), u, st)) or commit(q, u, st)
    chain.Chain = lambda s: ch
    try:
        chain.run(sc, [0.0, 5.0, 0.0], step=0.05)
    finally:
        chain.Chain = type(ch)
    worst = 0.0
    rng = np.random.default_rng(1)
    for k in np.linspace(2, len(seen) - 1, 8).astype(int):
        q, u, st = seen[k]
        q = q + 1e-4 * rng.standard_normal(q.shape)
        Ha = ch.hessian(q, u, st)
        Hf = ch.hessian_fd(q, u, st, ch.gradient(q, u, st))
        worst = max(worst, np.abs(Ha - Hf).max() / np.abs(Ha).max())
    print("analytic against finite-difference Hessian: %.2g of its largest entry" % worst)
    if worst > 1e-6:
        fails.append("Hessian: analytic and finite differences differ by %.3g" % worst)
    return fails


def main():
    only = sys.argv[1:]
    failures = check_truth_alone()
    with tempfile.TemporaryDirectory() as tmp:
        for label, travel in CONFIGS:
            if only and label not in only:
                continue
            r = run_one(label, travel, tmp)
            print("%-12s peak %.2f / %.2f N (%.3f%%), peak travel diff %.3f mm, snap %.2f / "
                  "%.2f mm, rise RMS %.3f%%, collapsed RMS %.2f%% (end %.2f / %.2f N), unloading "
                  "RMS %.2f%%; %.0f s tubedem, %.0f s truth"
                  % (label, r["peak_tubedem"], r["peak_truth"], 100 * r["peak_rel"],
                     r["peak_travel"], r["snap_tubedem"], r["snap_truth"], 100 * r["rise_rel"],
                     100 * r["collapsed_rel"], r["collapsed_tubedem"], r["collapsed_truth"],
                     100 * r["unload_rel"], r["t_tubedem"], r["t_truth"]), flush=True)
            for k, tol in TOL.items():
                if not r[k] <= tol:
                    failures.append("%s: %s = %.4g, tolerance %.4g" % (label, k, r[k], tol))
    for f in failures:
        print("FAIL", f)
    if failures:
        sys.exit(1)
    print("truth chain agrees with tubedem bend --true-inertia")


if __name__ == "__main__":
    main()
