#!/usr/bin/env python3
"""bend_plot.py: the three-point bending test of one Table 1/2
configuration from Python, plotted with matplotlib (Agg, a PNG file).

    python3 python/examples/bend_plot.py [--config 0..9] [--travel MM]
                                         [--true-inertia] [-o bend.png]

By default the accelerated quasi-static mode (inertia x1000, 10 mm/s: the
1 mm/s curve within 0.1% of its peak, in a fraction of a second);
--true-inertia runs the paper's 1 mm/s at true inertia (about a minute).
Prints the peak force and the plunger travel at the peak.
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
try:
    import tubedem
except ModuleNotFoundError:  # not installed: the package of this source tree
    sys.path.insert(0, os.path.join(HERE, ".."))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tubedem  # noqa: E402,F811


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=int, default=0, help="Table 2 set, 0..9 (default 0)")
    ap.add_argument("--travel", type=float, default=10.0, help="plunger travel, mm (default 10)")
    ap.add_argument("--true-inertia", action="store_true",
                    help="the paper's 1 mm/s at true inertia (slow)")
    ap.add_argument("-o", "--output", default="bend.png", help="PNG to write (default bend.png)")
    a = ap.parse_args()

    label = tubedem.table2_label(a.config)
    last = [0.0]

    def progress(fraction):
        if fraction - last[0] >= 0.1 or fraction >= 1.0:
            print("\r%s: %3.0f%%" % (label, 100 * fraction), end="", file=sys.stderr, flush=True)
            last[0] = fraction

    tty = sys.stderr.isatty()  # the progress line only on a terminal
    r = tubedem.bend(table2=a.config, max_travel=a.travel * 1e-3,
                     sample_travel=min(a.travel * 1e-3 / 400, 2e-5),
                     accelerated=not a.true_inertia, progress=progress if tty else None)
    if tty:
        print(file=sys.stderr)
    peak, at = r.result["peak_force"], r.result["peak_travel"]
    print("%s: peak force %.2f N at %.3f mm of travel (%d samples, %d steps of %.3g s)"
          % (label, peak, at * 1e3, len(r.samples), r.result["steps"], r.result["dt"]))

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    ax.plot(r.samples["travel"] * 1e3, r.samples["force"], lw=1.4, label="plunger force")
    ax.plot([at * 1e3], [peak], "o", ms=5, label="peak %.1f N" % peak)
    ax.set_xlabel("plunger travel (mm)")
    ax.set_ylabel("force (N)")
    mode = "1 mm/s, true inertia" if a.true_inertia else "accelerated quasi-static mode"
    ax.set_title("Three-point bending, %s (%s)" % (label, mode))
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.output)
    print("wrote %s" % a.output)


if __name__ == "__main__":
    main()
