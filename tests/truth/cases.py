"""The blind suite's cases: seeded random draws of tube, tests, machine and
hidden effects, each writing a measurement file (format 1) and carrying its
truth label.

Three sources:
  a  tubedem's own simulator (`tubedem bend --from --model --true-inertia`)
     with parameter sets drawn over the whole fit box (docs/diagnose.md § 3),
     the model's extensions for effects inside the tube, rig.py for the rig;
  b  the planar quasi-static chain (chain.py), effects inside it (joint.py,
     contact.py) or afterwards (rig.py);
  c  the real files tests/data/real/*.csv.

A case's label is the set of cause ids hidden ({"none"} for a control);
`accept` lists the answers that are correct (the label itself, and for a
few truths an alternative that describes the same physics with the
program's candidates, said where it is defined). Real files accept a set
of defensible answers (see REAL_PRIMARY and REAL_ALLOWED).

The draws happen when the case list is built (cheap, deterministic); the
sizes that depend on the curve (travel, peak force, peak moment) are
resolved in make() from a sizing run of the baseline, so an effect is
drawn as a fraction of what the curve shows (from barely detectable to
strong) rather than in absolute units that would mean nothing on another
tube.
"""
import json
import math
import os

import numpy as np

from . import chain, joint, measurement, paper, rig, tubedem

CAUSES = ("rig_compliance", "seating", "plastic_hinge", "viscoelastic", "pre_peak_yield",
          "support_friction", "plastic_denting", "contact_stiffness", "fracture",
          "specimen_variability")

HERE = os.path.dirname(os.path.abspath(__file__))
REAL_DIR = os.path.join(HERE, "..", "data", "real")

# Real maize brace roots (tests/data/real/README.md): the curves bend over
# well before the peak (yield), most break with a sudden drop (fracture),
# and the six specimens of a plot differ three- to fourfold in peak force
# under one header geometry (specimen variability). An answer is defensible
# when it names at least one of these and nothing outside REAL_ALLOWED:
# the solid root under a 2.5 mm nose indents far more than Eq. 17's ring
# (written for a tube whose wall is "just under the radius") and does not
# recover, so a softer contact or a plastic dent is physics the curves
# allow. A rig compliance or a seating toe is not (the rise is steep from
# the preload on, with no toe), nor rate effects (one rate), a permanent
# set (no unloading) or support friction (one geometry cannot show it).
REAL_PRIMARY = frozenset({"pre_peak_yield", "fracture", "specimen_variability"})
REAL_ALLOWED = REAL_PRIMARY | {"plastic_denting", "contact_stiffness"}

# Samples a test at most (the sampling interval is doubled until the test
# fits): 1500, and 500 for the CI subset, whose run time is bounded.
CI_SAMPLES = 500

# The CI regression gate (diagnose_suite.py --subset gate): cases of the CI
# subset, from every source, that the diagnosis answers correctly; each must
# stay correct. The rest of the CI subset and of the suite are measured and
# reported (docs/diagnose.md, section 8), not required.
GATE = frozenset({"a10-hinge", "a14-variab", "b05-contact", "c01-maize1267"})


# -- draws ---------------------------------------------------------------------

TUBE_KINDS = {
    # D range mm, D/t range, E range Pa, Poisson, density kg/m^3
    "copper": ((6.0, 22.0), (9.0, 20.0), (110e9, 130e9), 0.34, 8940.0),
    "pvc": ((12.0, 32.0), (8.0, 16.0), (2.6e9, 3.6e9), 0.38, 1400.0),
    "aluminium": ((8.0, 25.0), (10.0, 24.0), (68e9, 72e9), 0.33, 2700.0),
    "steel": ((6.0, 16.0), (8.0, 16.0), (195e9, 210e9), 0.29, 7850.0),
    "polymer": ((10.0, 25.0), (6.0, 12.0), (0.9e9, 1.6e9), 0.42, 950.0),
}


def draw_tube(rng, kind):
    (d0, d1), (r0, r1), (e0, e1), nu, rho = TUBE_KINDS[kind]
    D = rng.uniform(d0, d1)
    t = D / rng.uniform(r0, r1)
    E = rng.uniform(e0, e1)
    area = math.pi * ((D / 2) ** 2 - (D / 2 - t) ** 2) * 1e-6
    R = float(rng.choice([5.0, 10.0, 12.5, 15.0]))
    return dict(kind=kind, D=round(D, 2), t=round(t, 3), E=float("%.4g" % E), nu=nu,
                mass=float("%.4g" % (rho * area)), Rs=R, Rp=R)


def header_of(tube, noise_N=None):
    h = {"material": "%s tube %.2f x %.3f mm (blind suite)" % (tube["kind"], tube["D"], tube["t"]),
         "outer_diameter_mm": tube["D"], "wall_mm": tube["t"], "youngs_modulus_Pa": tube["E"],
         "poisson": tube["nu"], "mass_per_m_kg": tube["mass"],
         "support_radius_mm": tube["Rs"], "plunger_radius_mm": tube["Rp"],
         "friction_support": 0.4}
    if noise_N is not None:
        h["noise_N"] = float("%.4g" % noise_N)
    return h


def kb_beam(tube, span, n=7, N=20):
    """2 E I / (N r^2 S), N/m: a joint as stiff as a segment (docs/model.md)."""
    r, ri = tube["D"] / 2e3, (tube["D"] / 2 - tube["t"]) / 1e3
    I = math.pi / 4 * (r ** 4 - ri ** 4)
    S = (span + 2 * tube["D"]) / 1e3 / n
    return 2 * tube["E"] * I / (N * r ** 2 * S)


def logu(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_params_box(rng, kb0):
    """Over the whole fit box of `tubedem diagnose` (docs/diagnose.md § 3,
    fit_params_baseline): kb 0.15..2.5 kb0, p_ov 1e-4..1e4, theta_b
    0.1..4 deg, b 20..250, theta_b2 0.05..4 deg above theta_b, b2
    2e-3..0.2 rad."""
    tb = rng.uniform(0.1, 4.0)
    return dict(kb_N_m=logu(rng, 0.15, 2.5) * kb0, p_ov_per_m2=logu(rng, 1e-4, 1e4),
                theta_b_deg=tb, b=rng.uniform(20, 250), theta_b2_deg=tb + rng.uniform(0.05, 4.0),
                b2_rad=logu(rng, 2e-3, 0.2))


def draw_params_physical(rng, kb0):
    """Around what the paper fitted (Table 2): kb 0.35..0.9 of the beam value,
    theta_b 0.4..2.6 deg, theta_b2 0.35..1.6 deg above it, b 80..150, b2
    0.012..0.035 rad."""
    tb = rng.uniform(0.4, 2.6)
    return dict(kb_N_m=rng.uniform(0.35, 0.9) * kb0, p_ov_per_m2=logu(rng, 1e-3, 1e3),
                theta_b_deg=tb, b=rng.uniform(80, 150), theta_b2_deg=tb + rng.uniform(0.35, 1.6),
                b2_rad=logu(rng, 0.012, 0.035))


# -- cases ---------------------------------------------------------------------

class Case:
    """One blind case. hidden: the cause ids (empty for a control). plan:
    tests, machine and noise; effects: cause id -> its drawn sizes."""

    def __init__(self, cid, source, hidden, seed, ci=False, accept=None, requires=(), note="",
                 tube=None, plan=None, effects=None, params=None, real=None):
        self.id = cid
        self.source = source
        self.hidden = frozenset(hidden)
        self.seed = seed
        self.ci = ci
        self.requires = tuple(requires)
        self.note = note
        self.tube, self.plan, self.effects, self.params = tube, plan, effects or {}, params
        self.real = real
        self.accept = [frozenset(a) for a in (accept or [])] or [self.label]

    @property
    def label(self):
        return self.hidden if self.hidden else frozenset({"none"})

    def label_text(self):
        if self.source == "c":
            return "defensible (real)"  # REAL_PRIMARY and REAL_ALLOWED
        return "+".join(sorted(self.label))

    def correct(self, answer):
        """answer: a frozenset of cause ids, {"none"}, or {"unexplained"}."""
        if self.source == "c":
            return bool(answer) and answer <= REAL_ALLOWED and bool(answer & REAL_PRIMARY)
        return answer in self.accept

    def spec(self):
        """What make() builds from (for the cache key and the record)."""
        return dict(id=self.id, source=self.source, hidden=sorted(self.hidden), seed=self.seed,
                    tube=self.tube, plan=self.plan, effects=self.effects, params=self.params,
                    real=self.real)

    def make(self, out_dir, exe):
        """Write the case's measurement file; return (path, record dict)."""
        path = os.path.join(out_dir, self.id + ".csv")
        if self.source == "c":
            src = os.path.join(REAL_DIR, self.real)
            with open(src, encoding="utf-8") as f, open(path, "w", encoding="utf-8") as g:
                g.write(f.read())
            return path, dict(spec=self.spec())
        rec = _build(self, out_dir, exe, path)
        with open(os.path.join(out_dir, self.id + ".json"), "w", encoding="utf-8") as f:
            json.dump(rec, f, indent=1, default=float)
        return path, rec


def _plan(rng, spans, per_span=1, rates=None, unload=None, sampling=None, noise=None,
          travel_factor=None):
    """Tests and machine. rates: the nominal rate per test (mm/s) or None to
    draw one for the file."""
    tests = []
    if rates is None:
        r = float(rng.choice([1 / 60, 2 / 60, 5 / 60, 10 / 60, 0.5, 1.0, 2.0]))
        rates = [r] * (len(spans) * per_span)
    k = 0
    for s in spans:
        for j in range(per_span):
            tests.append(dict(name="s%d_%d" % (s, j + 1) if per_span > 1 else "s%d" % s,
                              span=float(s), rate=float(rates[k % len(rates)])))
            k += 1
    if unload is None:
        unload = bool(rng.random() < 0.5)
    if sampling is None:
        sampling = "time" if rng.random() < 0.5 else "step"
    if noise is None:
        noise = {}
    kind = noise.get("kind") or ("filtered" if rng.random() < 0.5 else "white")
    nz = dict(frac=noise.get("frac", logu(rng, 0.001, 0.008)), kind=kind,
              cutoff=float(rng.uniform(0.1, 0.4)),
              filter_signal=bool(kind == "filtered" and sampling == "time"),
              resolution_frac=float(rng.choice([0.0, 0.1, 0.25])),
              header=bool(noise.get("header", rng.random() < 0.5)))
    return dict(tests=tests, unload=unload, sampling=sampling,
                step=float(rng.choice([0.01, 0.02, 0.05])), noise=nz,
                travel_factor=travel_factor or float(rng.uniform(1.3, 1.8)),
                # a machine zeroed at a small preload in a third of the files
                preload_frac=float(rng.uniform(0.003, 0.02)) if rng.random() < 0.3 else 0.0)


def _spans(rng, tube, n):
    lo = max(120.0, 12 * tube["D"])
    base = rng.uniform(lo, max(lo + 20, 260.0))
    if n == 1:
        return [int(round(base / 10) * 10)]
    ratio = rng.uniform(1.35, 1.7)
    return [int(round(base / 10) * 10), int(round(base * ratio / 10) * 10)]


def all_cases():
    """The suite's cases, in order. Seeds fixed: the same list every run."""
    C = []

    def add(source, cid, hidden, seed, kind, nspans=2, per_span=1, ci=False, effects=None,
            rates=None, unload=None, noise=None, requires=(), accept=None, note=""):
        rng = np.random.default_rng(seed)
        tube = draw_tube(rng, kind)
        spans = _spans(rng, tube, nspans)
        plan = _plan(rng, spans, per_span, rates=rates, unload=unload, noise=noise)
        draw = draw_params_box if source == "a" else draw_params_physical
        params = draw(rng, kb_beam(tube, spans[0]))
        while source == "a" and "fracture" in hidden and params["theta_b_deg"] < 0.4:
            # the program's fracture angle is at least 0.5 deg: 70 % of the
            # buckle's onset angle must reach it
            params = draw(rng, kb_beam(tube, spans[0]))
        if ci:
            plan["max_samples"] = CI_SAMPLES
        C.append(Case(cid, source, hidden, seed, ci=ci, tube=tube, plan=plan,
                      effects=_draw_effects(rng, hidden, effects or {}), params=params,
                      requires=requires, accept=accept, note=note))

    def a(*args, **kw):
        add("a", *args, **kw)

    def b(*args, **kw):
        add("b", *args, **kw)

    two_rates = lambda lo: [lo, 10 * lo]
    # (a) tubedem's simulator, parameters over the whole fit box
    a("a01-none", [], 101, "pvc", ci=True, unload=False)
    a("a02-none", [], 102, "copper", unload=True, noise=dict(kind="filtered"))
    a("a03-none", [], 103, "aluminium", nspans=1, per_span=3, unload=True)
    a("a04-none", [], 104, "polymer", unload=False, noise=dict(header=True))
    a("a05-none", [], 105, "steel", unload=True, noise=dict(kind="white"))
    a("a06-rig", ["rig_compliance"], 106, "copper", ci=True, unload=False)
    a("a07-rig", ["rig_compliance"], 107, "pvc", unload=True)
    a("a08-seating", ["seating"], 108, "pvc", ci=True, unload=False,
      effects=dict(seating=dict(kind="gap")))
    a("a09-seating", ["seating"], 109, "aluminium", unload=True,
      effects=dict(seating=dict(kind="soft")))
    a("a10-hinge", ["plastic_hinge"], 110, "copper", ci=True, unload=True)
    a("a11-visco", ["viscoelastic"], 111, "pvc", per_span=2, ci=True, rates=two_rates(1.0),
      unload=False)
    a("a12-yield", ["pre_peak_yield"], 112, "copper", unload=False)
    a("a13-dent", ["plastic_denting"], 113, "pvc", unload=True)
    a("a14-variab", ["specimen_variability"], 114, "pvc", per_span=2, ci=True, unload=False)
    a("a15-contact", ["contact_stiffness"], 115, "pvc", unload=False,
      requires=["contact_stiffness"], effects=dict(contact_stiffness=dict(factor=6.0)))
    a("a16-fracture", ["fracture"], 116, "copper", unload=False, requires=["fracture"],
      effects=dict(fracture=dict(kind="moment")))
    a("a17-rig+visco", ["rig_compliance", "viscoelastic"], 117, "pvc", nspans=1, per_span=2,
      ci=True, rates=two_rates(1.0), unload=False)
    # (b) the planar quasi-static chain
    b("b01-none", [], 201, "pvc", ci=True, unload=True)
    b("b02-none", [], 202, "copper", unload=True)
    b("b03-none", [], 203, "aluminium", nspans=1, per_span=2, unload=False)
    b("b04-none", [], 204, "polymer", unload=True, noise=dict(kind="filtered"))
    b("b05-contact", ["contact_stiffness"], 205, "pvc", ci=True, unload=False,
      effects=dict(contact_stiffness=dict(factor=float("inf"))))
    b("b06-contact", ["contact_stiffness"], 206, "polymer", unload=True,
      effects=dict(contact_stiffness=dict(factor=4.0)))
    b("b07-contact", ["contact_stiffness"], 207, "pvc", unload=False,
      effects=dict(contact_stiffness=dict(factor=0.35)))
    b("b08-friction", ["support_friction"], 208, "pvc", ci=True, unload=True,
      effects=dict(support_friction=dict(mu=0.5)))
    b("b09-friction", ["support_friction"], 209, "aluminium", unload=True)
    b("b10-yield", ["pre_peak_yield"], 210, "copper", ci=True, unload=False)
    b("b11-yield", ["pre_peak_yield"], 211, "pvc", unload=True,
      accept=[{"pre_peak_yield"}, {"pre_peak_yield", "plastic_hinge"}],
      note="the truth's yield keeps its plastic rotation: the unloading shows a set that "
           "tubedem's pre_peak_yield (no memory) leaves to plastic_hinge")
    b("b12-hinge", ["plastic_hinge"], 212, "pvc", ci=True, unload=True)
    b("b13-hinge", ["plastic_hinge"], 213, "aluminium", unload=True)
    b("b14-visco", ["viscoelastic"], 214, "pvc", per_span=2, rates=two_rates(0.1),
      unload=False)
    dent_note = ("the truth's dent keeps its plastic part: the unloading shows a set that "
                 "tubedem's plastic_denting (no memory) leaves to plastic_hinge")
    b("b15-dent", ["plastic_denting"], 215, "pvc", ci=True, unload=True,
      accept=[{"plastic_denting"}, {"plastic_denting", "plastic_hinge"}], note=dent_note)
    b("b16-dent", ["plastic_denting"], 216, "polymer", unload=True,
      accept=[{"plastic_denting"}, {"plastic_denting", "plastic_hinge"}], note=dent_note)
    b("b17-fracture", ["fracture"], 217, "copper", ci=True, unload=False,
      effects=dict(fracture=dict(kind="angle")))
    b("b18-fracture", ["fracture"], 218, "pvc", unload=True,
      effects=dict(fracture=dict(kind="moment")))
    b("b19-rig", ["rig_compliance"], 219, "aluminium", unload=True)
    b("b20-seating", ["seating"], 220, "pvc", unload=False,
      effects=dict(seating=dict(kind="soft")))
    b("b21-variab", ["specimen_variability"], 221, "copper", nspans=1, per_span=5,
      unload=False)
    b("b22-seat+hinge", ["seating", "plastic_hinge"], 222, "pvc", ci=True, unload=True,
      effects=dict(seating=dict(kind="gap")))
    b("b23-yield+rig", ["pre_peak_yield", "rig_compliance"], 223, "copper", unload=False)
    # (c) real data
    C.append(Case("c01-maize1267", "c", [], 0, ci=True, real="maize-1267.csv",
                  note="Instron, 6 specimens, span 17 mm, 1 mm/min"))
    C.append(Case("c02-maize1321", "c", [], 0, ci=False, real="maize-1321.csv",
                  note="Instron, 6 specimens, span 17 mm, 1 mm/min"))
    return C


def _draw_effects(rng, hidden, given):
    """Each hidden cause's sizes, drawn from barely detectable to strong
    (fractions of what the baseline curve shows; resolved in make())."""
    e = {}
    for c in sorted(hidden):
        g = dict(given.get(c, {}))
        if c == "rig_compliance":  # c F_peak as a fraction of the peak travel
            g.setdefault("frac", logu(rng, 0.04, 0.3))
        elif c == "seating":
            g.setdefault("kind", "gap" if rng.random() < 0.5 else "soft")
            g.setdefault("frac", rng.uniform(0.04, 0.15))  # of the peak travel
            g.setdefault("force_frac", rng.uniform(0.02, 0.1))  # soft toe: F_s / F_peak
        elif c == "plastic_hinge":
            g.setdefault("hinge", rng.uniform(0.3, 0.85))
        elif c == "viscoelastic":
            g.setdefault("n", rng.uniform(0.04, 0.2))
        elif c == "pre_peak_yield":  # of the baseline's peak moment
            g.setdefault("frac", rng.uniform(0.6, 0.88))
            g.setdefault("hardening", rng.uniform(0.01, 0.08))
        elif c == "support_friction":  # static mu, kinetic as a fraction of it
            g.setdefault("mu", rng.uniform(0.3, 0.6))
            g.setdefault("kinetic", rng.uniform(0.7, 1.0))
        elif c == "plastic_denting":  # of the baseline's peak force
            g.setdefault("frac", rng.uniform(0.25, 0.6))
            g.setdefault("ratio", rng.uniform(0.1, 0.35))
        elif c == "contact_stiffness":
            g.setdefault("factor", float(rng.choice([np.inf, rng.uniform(3, 8),
                                                     rng.uniform(0.25, 0.5)])))
        elif c == "fracture":
            # kind "moment": before the buckle, at a fraction of the peak
            # moment, the broken joint keeping 30-50 % of its moment (far more
            # than a flattened section carries, so no buckle imitates it);
            # kind "angle": the collapsed hinge tears, to nearly nothing, at
            # an angle 30-70 % of the way from its angle just after the
            # collapse to its angle at the largest travel: a drop after the
            # collapse, where the model's force only rises
            g.setdefault("kind", "moment" if rng.random() < 0.5 else "angle")
            if g["kind"] == "moment":
                g.setdefault("frac", rng.uniform(0.7, 0.95))
                g.setdefault("residual", rng.uniform(0.3, 0.5))
            else:
                g.setdefault("at", rng.uniform(0.3, 0.7))
                g.setdefault("residual", rng.uniform(0.02, 0.1))
        elif c == "specimen_variability":  # lognormal spread of per-test factors
            g.setdefault("kb_sd", rng.uniform(0.1, 0.25))
            g.setdefault("threshold_sd", rng.uniform(0.05, 0.15))
        else:
            raise KeyError(c)
        e[c] = g
    return e


# -- building a case's file ------------------------------------------------------

def _build(case, out_dir, exe, path):
    rng = np.random.default_rng(case.seed + 7919)
    tube, plan, eff = case.tube, case.plan, case.effects
    tests = plan["tests"]
    spans = sorted({t["span"] for t in tests})
    params = dict(case.params)
    sim = _TubedemSim(case, out_dir, exe) if case.source == "a" else _ChainSim(case)
    # sizing: the baseline's peak per span (redraw the parameters when the
    # tube does not buckle within span/6: a machine would stop there)
    for attempt in range(40):
        size = sim.size(params, spans)
        if size is not None:
            break
        prng = np.random.default_rng(case.seed * 100 + attempt)
        kb0 = kb_beam(tube, spans[0])
        params = (draw_params_box if case.source == "a" else draw_params_physical)(prng, kb0)
    else:
        raise RuntimeError("%s: no parameter set buckles within span/6" % case.id)
    fpk = min(size[s]["force"] for s in spans)
    ppk = min(size[s]["travel"] for s in spans)
    for t in tests:
        t["travel"] = round(size[t["span"]]["travel"] * plan["travel_factor"], 2)
        t["unload_to"] = 0.0 if plan["unload"] else None
    if case.source == "b" and eff.get("fracture", {}).get("kind") == "angle":
        for s in spans:
            travel = max(t["travel"] for t in tests if t["span"] == s)
            a_post, a_end = sim.angles(params, s, travel)
            size[s]["alpha_fracture"] = a_post + eff["fracture"]["at"] * (a_end - a_post)
    # per-test baseline parameters (specimen variability)
    per_test = [dict(params) for _ in tests]
    if "specimen_variability" in eff:
        v = eff["specimen_variability"]
        for p in per_test:
            p["kb_N_m"] *= math.exp(rng.normal(0, v["kb_sd"]))
            f = math.exp(rng.normal(0, v["threshold_sd"]))
            p["theta_b_deg"] *= f
            p["theta_b2_deg"] *= f
    curves = sim.run(per_test, tests, eff, size)
    # the machine
    nz = plan["noise"]
    sigma = max(nz["frac"] * fpk, 0.01)
    r_kw = dict(noise_N=sigma, noise_kind=nz["kind"], filter_cutoff=nz["cutoff"],
                filter_signal=nz["filter_signal"], resolution_N=nz["resolution_frac"] * sigma)
    if plan.get("preload_frac") and "seating" not in eff:
        # (a machine zeroed at a preload has taken up the seating: no toe)
        r_kw["preload_N"] = plan["preload_frac"] * fpk
    if "rig_compliance" in eff:
        r_kw["compliance_mm_per_N"] = eff["rig_compliance"]["frac"] * ppk / fpk
    if "seating" in eff:
        s = eff["seating"]
        r_kw.update(seating_mm=s["frac"] * ppk, seating_kind=s["kind"],
                    seating_force_N=s["force_frac"] * fpk)
    out_tests = []
    for t, (u, F) in zip(tests, curves):
        path_len = 2 * t["travel"] if plan["unload"] else t["travel"]
        if plan["sampling"] == "time":
            dt = 0.1
            while path_len / (t["rate"] * dt) > plan.get("max_samples", 1500):
                dt = {0.1: 0.2, 0.2: 0.5, 0.5: 1.0}.get(dt, dt * 2)
            kw = dict(sample_dt_s=dt)
        else:
            dd = plan["step"]
            while path_len / dd > plan.get("max_samples", 1500):
                dd *= 2
            kw = dict(sample_dd_mm=dd)
        m = rig.Rig(unload_to_mm=0.0 if plan["unload"] else None, **kw, **r_kw)
        tt, dd_, ff = m.apply(u, F, t["rate"], rng)
        out_tests.append(measurement.Test(t["name"], t["span"], t["rate"], dd_, ff, tt))
    header = header_of(tube, sigma if nz["header"] else None)
    measurement.write(path, header, out_tests,
                      comments=["blind suite case %s (source %s); what is hidden is in the "
                                "suite's record, not here" % (case.id, case.source)])
    return dict(spec=case.spec(), params=params, per_test=per_test, size=size,
                sigma=sigma, rig=r_kw, tests=tests, extra=sim.extra)


class _ChainSim:
    """Source b: the planar truth."""

    def __init__(self, case):
        self.case = case
        self.extra = {}

    def _scene(self, params, span, rate=1.0, eff=None, size=None):
        tb = self.case.tube
        eff = eff or {}
        je = joint.JointEffects()
        kw = {}
        if "viscoelastic" in eff:
            je.rate_factor = rate ** eff["viscoelastic"]["n"]
        if "pre_peak_yield" in eff:  # size in N m, the joint law in N mm
            je.yield_moment = eff["pre_peak_yield"]["frac"] * size["moment"] * 1e3
            je.yield_hardening = eff["pre_peak_yield"]["hardening"]
        if "plastic_hinge" in eff:
            je.hinge = eff["plastic_hinge"]["hinge"]
        if "fracture" in eff:
            f = eff["fracture"]
            if f["kind"] == "moment":
                je.fracture_moment = f["frac"] * size["moment"] * 1e3
            else:
                je.fracture_alpha = size["alpha_fracture"]
            je.fracture_residual = f["residual"]
        if "contact_stiffness" in eff:
            kw["dent_factor"] = eff["contact_stiffness"]["factor"]
        if "plastic_denting" in eff:
            kw["dent_yield_N"] = eff["plastic_denting"]["frac"] * size["force"]
            kw["dent_ratio"] = eff["plastic_denting"]["ratio"]
        if "support_friction" in eff:
            kw["mu_support"] = eff["support_friction"]["mu"]
            kw["mu_support_kinetic"] = eff["support_friction"]["mu"] * \
                eff["support_friction"]["kinetic"]
        return chain.Scene(tb["D"], tb["t"], tb["E"], tb["mass"], span, params,
                           support_radius_mm=tb["Rs"], plunger_radius_mm=tb["Rp"],
                           effects=je, **kw)

    def size(self, params, spans):
        out = {}
        for s in spans:
            sc = self._scene(params, s)
            cv = chain.run(sc, [0.0, s / 6.0], step=0.05, stop_after_drop=True)
            u, F = cv.arrays()
            i = int(np.argmax(F))
            if not (F[i:] < 0.5 * F[i]).any():
                return None
            out[s] = dict(force=float(F[i]), travel=float(u[i]), moment=float(cv.peak_moment),
                          alpha=float(cv.peak_alpha))
        return out

    def angles(self, params, span, travel):
        """The largest joint angle just after the collapse and at the largest
        travel, of the baseline (rad)."""
        sc = self._scene(params, span)
        seen = []
        cv = chain.run(sc, [0.0, travel], step=0.05,
                       on_state=lambda u, out: seen.append(np.abs(out["alpha"]).max()))
        u, F = cv.arrays()
        i = int(np.argmax(F))
        j = i + int(np.argmax(F[i:] < 0.5 * F[i]))
        return float(seen[j]), float(seen[-1])

    def run(self, per_test, tests, eff, size):
        curves = []
        for p, t in zip(per_test, tests):
            sz = size[t["span"]]
            sc = self._scene(p, t["span"], t["rate"], eff, sz)
            path = [0.0, t["travel"]] + ([0.0] if t["unload_to"] is not None else [])
            cv = chain.run(sc, path)
            self.extra.setdefault("events", {})[t["name"]] = cv.events
            curves.append(cv.arrays())
        return curves


class _TubedemSim:
    """Source a: tubedem's simulator through the program."""

    SIM_RATE = 5.0  # mm/s, true inertia: quasi-static within 0.05% of the peak

    def __init__(self, case, out_dir, exe):
        self.case, self.dir, self.exe = case, out_dir, exe
        self.sizer = _ChainSim(case)
        self.extra = {}

    def _header(self):
        return header_of(self.case.tube)

    def size(self, params, spans):
        # The baseline's peak from the planar truth, which is this model
        # (tests/test_truth_chain.py): the program's accelerated mode with
        # its servo takes minutes on the long travels a sizing run needs,
        # and the truth stops at the drop.
        return self.sizer.size(params, spans)

    def _extensions(self, eff, size, params):
        ext = {}
        if "plastic_hinge" in eff:
            ext["plastic_hinge"] = {"hinge": eff["plastic_hinge"]["hinge"]}
        if "viscoelastic" in eff:
            ext["viscoelastic"] = {"rate_exponent": eff["viscoelastic"]["n"]}
        if "pre_peak_yield" in eff:
            ext["pre_peak_yield"] = {"yield_moment_Nm": eff["pre_peak_yield"]["frac"]
                                     * size["moment"]}
        if "plastic_denting" in eff:
            ext["plastic_denting"] = {"yield_force_N": eff["plastic_denting"]["frac"]
                                      * size["force"], "ratio": eff["plastic_denting"]["ratio"]}
        if "contact_stiffness" in eff:
            ext["contact_stiffness"] = {"factor": eff["contact_stiffness"]["factor"]}
        if "fracture" in eff:
            # the program's fracture breaks a joint at a relative angle: a
            # fraction of the buckle's onset angle (2 theta_b) breaks it before
            # the buckle, as the moment kind of the truth does
            f = eff["fracture"]
            ext["fracture"] = {"angle_deg": f.get("frac", 0.85) * 2 * params["theta_b_deg"],
                               "residual": f["residual"]}
        if "support_friction" in eff:
            ext["support_friction"] = {"mu": eff["support_friction"]["mu"]}
        return ext

    def run(self, per_test, tests, eff, size):
        curves = []
        visco = "viscoelastic" in eff
        for k, (p, t) in enumerate(zip(per_test, tests)):
            tpl = os.path.join(self.dir, "%s.t%d.csv" % (self.case.id, k))
            rate = t["rate"] if visco else self.SIM_RATE
            tubedem.write_template(tpl, self._header(), [
                dict(name=t["name"], span_mm=t["span"], rate_mm_s=rate, travel_mm=t["travel"],
                     unload_to_mm=t["unload_to"])])
            model = os.path.join(self.dir, "%s.t%d.model" % (self.case.id, k))
            tubedem.write_model(model, p, self._extensions(eff, size[t["span"]], p))
            m = tubedem.bend(self.exe, tpl, tpl + ".out", model, true_inertia=True)
            curves.append((m.tests[0].displacement, m.tests[0].force))
        return curves
