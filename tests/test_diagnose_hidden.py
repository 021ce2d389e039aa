#!/usr/bin/env python3
# ctest-labels: long physics
"""Hidden-effect tests of `tubedem diagnose`: the committed generator
(`tubedem generate`, fixed seeds) makes a measurement file from the
simulator plus one hidden effect and force noise (0.5 N, a 0.01 N
resolution, a sample every 0.05 mm as a machine at 20 Hz and 1 mm/s would
give, two spans, two rates, two tests per span). The diagnosis runs blind
through the program (it is told nothing of what was hidden: every candidate
is tried) and must name exactly the hidden cause, or "none" on the control;
a named extension must lower the held-out (other span) RMSE.

The diagnosis runs with the program's default budget, as a user would run
it (about 30 s a file on two cores). rig_compliance is tried on three
seeds: with a halved budget, or before its profile got an explicit first
simplex and kb-raised starts, seating took its place on some of them (a
compliance absorbed into a softer tube), which one seed did not show."""
import json
import os
import subprocess
import sys
import tempfile
import time

BUILD = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "build"))
EXE = os.path.join(BUILD, "tubedem")

# (hidden cause, generator seed, unloading). Loading only to 8 mm where the
# effect shows on loading (half the simulation time); plastic_hinge's
# permanent set shows only on unloading. plastic_denting is not in the list:
# its extra displacement past a yield force is taken for other causes by
# this diagnosis (docs/diagnose.md, limits), and a test known to fail would
# prove nothing.
CASES = [("none", 11, False), ("rig_compliance", 12, False), ("rig_compliance", 21, False),
         ("rig_compliance", 22, False), ("seating", 13, False),
         ("viscoelastic", 14, False), ("pre_peak_yield", 15, False), ("plastic_hinge", 17, True)]
BUDGET = []  # the program's defaults


def main():
    only = sys.argv[1:]  # optional: a subset of causes, for development
    failures = []
    with tempfile.TemporaryDirectory() as d:
        for cause, seed, unload in CASES:
            if only and cause not in only:
                continue
            name = "%s-%d" % (cause, seed)
            data = os.path.join(d, name + ".csv")
            subprocess.run([EXE, "generate", "--cause", cause, "--seed", str(seed), "--quiet",
                            "-o", data] + ([] if unload else ["--no-unload"]),
                           check=True, timeout=300)
            report = os.path.join(d, name + ".json")
            t0 = time.time()
            p = subprocess.run([EXE, "diagnose", data, "--quiet", "--json", report,
                                "-o", os.path.join(d, name + ".model"), *BUDGET],
                               capture_output=True, text=True, timeout=900)
            dt = time.time() - t0
            if p.returncode != 0:
                failures.append("%s: diagnose failed: %s" % (name, p.stderr))
                continue
            with open(report) as f:
                r = json.load(f)
            causes = r["causes"]
            num = lambda v: float("nan") if v is None else v  # JSON null: not computed
            print("%-20s -> %-24s %5.0f s  RMSE %.3f -> %.3f N, held-out %.3f -> %.3f N, dBIC %.1f" % (
                name, ",".join(causes), dt, num(r["baseline"]["rmse"]), num(r["extended"]["rmse"]),
                num(r["baseline"]["heldout_rmse"]), num(r["extended"]["heldout_rmse"]),
                num(r["delta_bic"])))
            if causes != [cause]:
                failures.append("%s: named %s" % (name, causes))
                continue
            if cause != "none":
                # the named extension predicts the other span better
                if not num(r["extended"]["heldout_rmse"]) < num(r["baseline"]["heldout_rmse"]):
                    failures.append("%s: held-out RMSE not improved" % cause)
                if not r["delta_bic"] < -10:
                    failures.append("%s: BIC not lower by 10" % cause)
                # the right cause fits inside its range: a parameter on a
                # bound is what a stand-in for another effect looks like
                if r["at_bound"]:
                    failures.append("%s: parameters on a bound: %s" % (name, r["at_bound"]))
                # the extended model file is loadable like the baseline's
                m = subprocess.run([EXE, "bend", "--from", data, "--model",
                                    os.path.join(d, name + ".model"), "--quiet", "-o",
                                    os.path.join(d, name + ".sim.csv")],
                                   capture_output=True, text=True, timeout=300)
                if m.returncode != 0:
                    failures.append("%s: bend with the extended model: %s" % (name, m.stderr))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
