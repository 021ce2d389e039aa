#!/usr/bin/env python3
"""The tubedem program's interface: --help everywhere, exit 2 for usage
errors, 1 for bad files with the file and line named, and `bend` writing
the measurement format. Quick: only 1 mm bending runs."""
import os
import subprocess
import sys
import tempfile

BUILD = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "build"))
EXE = os.path.join(BUILD, "tubedem")
failures = []


def run(*args):
    p = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def main():
    if not os.path.exists(EXE):
        print("no", EXE)
        return 1
    rc, out, _ = run("--help")
    check(rc == 0 and "usage: tubedem COMMAND" in out, "tubedem --help")
    for cmd in ("bend", "fit", "diagnose", "generate"):
        rc, out, _ = run(cmd, "--help")
        check(rc == 0 and out.startswith("usage: tubedem " + cmd), cmd + " --help")
        rc, out2, _ = run("help", cmd)
        check(rc == 0 and out2 == out, "tubedem help " + cmd)
    rc, _, err = run()
    check(rc == 2, "no command: exit 2")
    for args in (("frobnicate",), ("fit",), ("fit", "a.csv", "b.csv"), ("fit", "a.csv", "--seed", "x"),
                 ("fit", "a.csv", "--evals", "0"), ("diagnose", "a.csv", "--only", "magic"),
                 ("bend", "--table2", "12", "-o", "x.csv"), ("bend",), ("generate", "--cause", "x", "-o", "y"),
                 ("diagnose", "--nope")):
        rc, _, err = run(*args)
        check(rc == 2 and err.strip() != "", "usage error exit 2: %s (got %d)" % (" ".join(args), rc))
    with tempfile.TemporaryDirectory() as d:
        rc, _, err = run("fit", os.path.join(d, "missing.csv"))
        check(rc == 1 and "missing.csv" in err, "missing file: exit 1, named")
        bad = os.path.join(d, "bad.csv")
        with open(bad, "w") as f:
            f.write("# tubedem-measurement 1\n# outer_diameter_mm = 16\n# wall_mm = 9\n")
        rc, _, err = run("diagnose", bad)
        check(rc == 1 and "bad.csv:3:" in err and "at most the outer radius" in err, "malformed file: line named: " + err)
        out = os.path.join(d, "sim.csv")
        rc, _, err = run("bend", "--table2", "6", "--travel", "1", "--quiet", "-o", out)
        check(rc == 0, "bend from options: " + err)
        with open(out) as f:
            lines = f.read().splitlines()
        check(lines[0] == "# tubedem-measurement 1", "bend output's first line")
        header = [l for l in lines if not l.startswith("#")][0]
        check(header == "test,span_mm,rate_mm_s,time_s,displacement_mm,force_N", "bend columns")
        rows = [l.split(",") for l in lines if not l.startswith("#")][1:]
        check(len(rows) > 50 and float(rows[-1][4]) > 0.99 and float(rows[-1][5]) > 10,
              "bend curve reaches 1 mm with force")
        # the simulated file is a measurement file: bend can read it back
        out2 = os.path.join(d, "sim2.csv")
        model = os.path.join(d, "m.model")
        with open(model, "w") as f:
            f.write("# tubedem-model 1\nlaw = combined\nkb_N_m = 242000\np_ov_per_m2 = 0.0032\n"
                    "theta_b_deg = 0.55\nb = 107.3\ntheta_b2_deg = 1.06\nb2_rad = 0.032\n")
        rc, _, err = run("bend", "--from", out, "--model", model, "--quiet", "-o", out2)
        check(rc == 0, "bend --from --model: " + err)
        with open(out2) as f:
            rows2 = [l.split(",") for l in f.read().splitlines() if not l.startswith("#")][1:]
        # the same Table 2 set as --table2 6: the same curve (same scene, same steps)
        check(abs(float(rows2[-1][5]) - float(rows[-1][5])) < 1e-6 * float(rows[-1][5]),
              "bend --from with the same parameters reproduces the curve")
        with open(model, "a") as f:
            f.write("mystery = 1\n")
        rc, _, err = run("bend", "--from", out, "--model", model, "-o", out2)
        check(rc == 1 and "m.model:9:" in err, "bad model file named with its line: " + err)
        # an input is never an output, whatever the spelling (issue 17)
        alias = os.path.join(d, "alias.csv")
        os.symlink(out, alias)
        for args, what in ((("bend", "--from", out, "--quiet", "-o", out), "bend --from X -o X"),
                           (("bend", "--from", out, "--model", model, "-o", model),
                            "bend --model M -o M"),
                           (("fit", alias, "-o", out), "fit X -o X through a link"),
                           (("fit", out, "--json", out), "fit X --json X"),
                           (("diagnose", out, "-o", alias), "diagnose X -o X through a link")):
            before = open(out).read() if os.path.exists(out) else None
            rc, _, err = run(*args)
            check(rc == 2 and "is the input" in err, what + ": refused: " + err)
            check(open(out).read() == before, what + ": the input untouched")
        # numbers are plain decimals, and runs stay bounded
        for args, word in ((("bend", "--span", "0x10", "-o", out2), "decimal"),
                           (("bend", "--travel", "inf", "-o", out2), "decimal"),
                           (("bend", "--travel", "1e300", "-o", out2), "at most"),
                           (("generate", "--cause", "none", "--travel", "1e300", "--step", "1e299",
                             "-o", out2), "at most"),
                           (("generate", "--cause", "none", "--seed", "1e300", "-o", out2), "2^53")):
            rc, _, err = run(*args)
            check(rc == 2 and word in err, "refused: %s: %s" % (" ".join(args), err))
        rc, _, err = run("bend", "--true-inertia", "--rate", "1e-9", "--travel", "1", "-o", out2)
        check(rc == 1 and "at most 1e+10" in err, "a run of more than 1e10 steps refused: " + err)
    print("%d failure(s)" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
