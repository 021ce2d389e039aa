#!/usr/bin/env python3
"""fit_real.py: calibrate the model to a real measurement file with the
program's fit (or diagnose) from Python, and plot the fitted curves on the
measured ones.

    python3 python/examples/fit_real.py [FILE] [--diagnose] [--evals N]
                                        [--tests s1,s2] [-o fit.png]

FILE defaults to the maize brace roots of plot 1267 (tests/data/real/ or
../shared/data/real/ from the source tree; Hostetler, Erndwein et al. 2022).
fit and diagnose run the program `tubedem` (built with NLopt) and return
its JSON report; the fitted model is then run from Python for each test
with tubedem.bend(model=...), as the fit ran it. --tests fits only the
named tests (written to a temporary file first), which keeps a run short.

On the maize roots the paper's six parameters with one geometry for all
specimens fit poorly (R^2 about 0.1 for s1 and s2, about 6 s): the roots
yield before the peak, break, and differ from each other. --diagnose
(about 2.5 minutes for s1 and s2 with the settings below) names those
causes (fracture, specimen_variability, pre_peak_yield); the plotted
model is then the family's extended model, without each test's own
factors.
"""
import argparse
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
try:
    import tubedem
except ModuleNotFoundError:  # not installed: the package of this source tree
    sys.path.insert(0, os.path.join(HERE, ".."))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tubedem  # noqa: E402,F811


def default_file():
    for d in (os.path.join(SOURCE, "tests", "data", "real"),
              os.path.join(SOURCE, "..", "shared", "data", "real"),
              "/work/shared/data/real"):
        p = os.path.join(d, "maize-1267.csv")
        if os.path.exists(p):
            return p
    sys.exit("fit_real.py: no maize-1267.csv found; give a measurement file")


def subset(m, names, path):
    """A copy of measurement m with only the named tests, written to path."""
    out = tubedem.Measurement()
    for k in ("outer_diameter", "wall", "youngs_modulus", "poisson", "mass_per_length",
              "support_radius", "plunger_radius", "friction_support", "tube_length", "noise"):
        setattr(out, k, getattr(m, k))
    out.material = m.material
    for key, value in m.extra.items():
        out.set_extra(key, value)
    tests = {t["name"]: t for t in m.tests}
    for n in names:
        if n not in tests:
            sys.exit("fit_real.py: no test '%s' in the file (tests: %s)" % (n, ", ".join(tests)))
        t = tests[n]
        out.add_test(n, t["span"], t["rate"], t["displacement"], t["force"], t["time"])
    out.write(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", nargs="?", default=None)
    ap.add_argument("--diagnose", action="store_true", help="diagnose instead of fit")
    ap.add_argument("--evals", type=int, default=60, help="evaluations per local run")
    ap.add_argument("--starts", type=int, default=2, help="random starts (fit) or Latin "
                    "hypercube points (diagnose)")
    ap.add_argument("--tests", default="s1,s2", help="tests to fit, comma-separated; "
                    "'all' for every test (default s1,s2)")
    ap.add_argument("-o", "--output", default="fit.png")
    a = ap.parse_args()
    path = a.file or default_file()
    m = tubedem.Measurement.read(path)
    with tempfile.TemporaryDirectory() as tmp:
        if a.tests != "all":
            p = os.path.join(tmp, "subset.csv")
            subset(m, a.tests.split(","), p)
            path, m = p, tubedem.Measurement.read(p)
        print("%s: %d tests (%s)" % (a.file or "maize-1267.csv", len(m), m.material))
        if a.diagnose:
            rep = tubedem.diagnose(path, evals=a.evals, starts=max(a.starts, 4), locals=1,
                                   ext_evals=30, heldout_evals=15)
            print("causes: %s%s" % (", ".join(rep["causes"]) or "none",
                                    "; a misfit remains unexplained" if rep["unexplained"] else ""))
        else:
            rep = tubedem.fit(path, evals=a.evals, starts=a.starts)
            for t in rep["tests"]:
                print("  %-6s R^2 %.4f  RMSE %.4g N" % (t["name"], t["r2"], t["rmse"]))
            for k, v in rep["parameters"].items():
                print("  %-14s %.5g +- %.2g" % (k, v["value"], v["sd"]))
        model = rep["model_file"]

        fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
        for i, t in enumerate(m.tests):
            r = tubedem.bend(m.bend_def(i, accelerated=True), model=model, test_rate=t["rate"])
            line, = ax.plot(t["displacement"] * 1e3, t["force"], lw=0.8, alpha=0.6,
                            label="%s measured" % t["name"])
            ax.plot(r.displacement * 1e3, r.force, "--", lw=1.4, color=line.get_color(),
                    label="%s model" % t["name"])
        ax.set_xlabel("displacement (mm)")
        ax.set_ylabel("force (N)")
        ax.set_title("%s: %s" % ("diagnose" if a.diagnose else "fit", m.material[:60]))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.output)
    print("wrote %s" % a.output)


if __name__ == "__main__":
    main()
