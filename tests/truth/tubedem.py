"""Running the `tubedem` program: model files, `bend --from` on a template
of tests, `diagnose --json`. Only the program's documented interface is
used (docs/diagnose.md, include/tubedem/model_file.h)."""
import json
import os
import subprocess
import time

from . import measurement

BASELINE_KEYS = ("kb_N_m", "p_ov_per_m2", "theta_b_deg", "b", "theta_b2_deg", "b2_rad")


class Refused(Exception):
    """The program refused a model file (an extension or key it lacks)."""


def write_model(path, params, extensions=None):
    """A model file (version 1): params has the six baseline keys;
    extensions maps an extension id to {key: value} (model-file units)."""
    ext = extensions or {}
    with open(path, "w", encoding="utf-8") as f:
        f.write("# tubedem-model 1\nlaw = combined\n")
        for k in BASELINE_KEYS:
            f.write("%s = %.10g\n" % (k, params[k]))
        f.write("extensions = %s\n" % (", ".join(ext) if ext else "none"))
        for e, kv in ext.items():
            for k, v in kv.items():
                f.write("%s.%s = %.10g\n" % (e, k, v))


def write_template(path, header, tests):
    """A measurement file that only describes tests for `bend --from`: each
    test a dict with name, span_mm, rate_mm_s, travel_mm (largest) and
    unload_to_mm (None: loading only)."""
    ts = []
    for t in tests:
        d = [0.0, t["travel_mm"]]
        if t.get("unload_to_mm") is not None:
            d.append(t["unload_to_mm"])
        ts.append(measurement.Test(t["name"], t["span_mm"], t["rate_mm_s"], d, [0.0] * len(d)))
    measurement.write(path, header, ts)


def bend(exe, template, out, model=None, true_inertia=True, timeout=1800):
    """Simulate every test of template; returns the measurement read back.
    Raises Refused when the program rejects the model file."""
    cmd = [exe, "bend", "--from", template, "-o", out, "--quiet"]
    if model:
        cmd += ["--model", model]
    if true_inertia:
        cmd.append("--true-inertia")
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        msg = (p.stderr or p.stdout).strip()
        if model and ("model" in msg or model in msg):
            raise Refused(msg)
        raise RuntimeError("tubedem bend failed (%d): %s" % (p.returncode, msg))
    return measurement.read(out)


def diagnose(exe, data, report, extra=(), env=None, timeout=7200):
    """Run `tubedem diagnose DATA --json REPORT`; returns (report dict or
    None, seconds, stderr tail)."""
    t0 = time.time()
    cmd = [exe, "diagnose", data, "--json", report, "--quiet",
           "-o", os.path.splitext(report)[0] + ".model"] + list(extra)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    dt = time.time() - t0
    if p.returncode != 0 or not os.path.exists(report):
        return None, dt, (p.stderr or p.stdout)[-2000:]
    with open(report, encoding="utf-8") as f:
        return json.load(f), dt, ""
