#!/usr/bin/env python3
"""python_law_speed.py: the cost of a joint law written in Python (through
the public vtable, cffi callbacks) against the built-in linear law, in one
process, median of several runs:

  kernel: tubedem_joint_evaluate on COUNT joints per call (one callback a call)
  step:   a 7-segment tube stepped by its world (one callback per step for
          the 6 joints)

    TUBEDEM_LIBRARY=build/release python3 bench/python_law_speed.py [--runs 7]

Prints CSV "name,value,unit". The Python law is the one of
python/tests/test_laws.py (numpy on the callback's array views).
"""
import argparse
import os
import platform
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "python"))

import numpy as np  # noqa: E402

import tubedem  # noqa: E402


class PyLinear:
    name = "py_linear"
    state_size = 0

    def __init__(self, kb):
        self.kb = kb

    def evaluate(self, joint, kin, state_in, state_out, out):
        r2n = joint.n_springs * joint.outer_radius ** 2 / 2
        m = np.zeros((len(kin), 3))
        m[:, :2] = self.kb * r2n * kin["bend"]
        tubedem.apply_moment(kin, m, out)
        out["alpha"] = kin["alpha"]
        out["bend_moment"] = np.hypot(out["moment"][:, 0], out["moment"][:, 1])
        out["energy"] = 0.5 * self.kb * r2n * kin["alpha"] ** 2

    def stiffness_bound(self, joint):
        return self.kb * joint.n_springs * joint.outer_radius ** 2 / 2, 0.0


def median_time(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--count", type=int, default=1000, help="joints per kernel call")
    ap.add_argument("--calls", type=int, default=200, help="kernel calls per run")
    ap.add_argument("--steps", type=int, default=2000, help="world steps per run")
    a = ap.parse_args()
    kb = 2e5
    laws = {"builtin": tubedem.JointLaw("linear", kb=kb),
            "python": tubedem.JointLaw(PyLinear(kb))}
    joint = tubedem.joint_def(outer_radius=4.12e-3, wall=0.64e-3, segment_length=0.2 / 7)
    rng = np.random.default_rng(1)
    inp = np.zeros(a.count, tubedem.dtype("tubedem_joint_input"))
    phi = rng.uniform(-0.05, 0.05, (a.count, 2))
    ang = np.hypot(phi[:, 0], phi[:, 1])
    inp["rot_a"] = (1, 0, 0, 0)
    inp["rot_b"][:, 0] = np.cos(ang / 2)
    inp["rot_b"][:, 1:3] = np.sin(ang / 2)[:, None] * phi / ang[:, None]

    def kernel(law):
        def run():
            for _ in range(a.calls):
                law.evaluate(joint, inp)
        return run

    def stepping(law):
        w = tubedem.World(dt=1e-6, gravity=(0, 0, 0))
        t = w.add_tube(law, n_segments=7)
        seg = t.segments()
        seg["vel"][:, 2] = 0.2 * (-1.0) ** np.arange(7)
        t.set_segments(seg)
        return lambda: w.step(a.steps)

    res = {}
    for name, law in laws.items():
        kernel(law)()  # warm-up
        res[("kernel", name)] = median_time(kernel(law), a.runs) / (a.calls * a.count)
        run = stepping(law)
        run()
        res[("step", name)] = median_time(run, a.runs) / a.steps
    print("# python_law_speed, tubedem %s, %s, python %s, numpy %s, %d cores, median of %d runs"
          % (tubedem.__version__, platform.node(), platform.python_version(), np.__version__,
             os.cpu_count(), a.runs))
    print("name,value,unit")
    for what, unit, scale in (("kernel", "ns_per_joint", 1e9), ("step", "us_per_step", 1e6)):
        for name in laws:
            print("%s_%s,%.4g,%s" % (what, name, res[(what, name)] * scale, unit))
        print("%s_ratio,%.4g,python/builtin" % (what, res[(what, "python")] /
                                                 res[(what, "builtin")]))
    print("load_average,%s," % open("/proc/loadavg").read().split()[0])


if __name__ == "__main__":
    main()
