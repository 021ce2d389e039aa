#!/usr/bin/env python3
"""The blind suite of `tubedem diagnose` (issue 15, item 6).

Cases from three sources (tests/truth/cases.py): (a) tubedem's own
simulator with parameter sets over the whole fit box, (b) the independent
planar quasi-static truth (tests/truth/chain.py), (c) the real maize files
(tests/data/real/). Each case writes a measurement file; the diagnosis runs
blind on it (`tubedem diagnose FILE --json R`, the program's own budget) and
its answer is R's "causes" (["none"] for none; [] with "unexplained": true
for a misfit no candidate explains).

Prints the case list, each answer with its run time, the confusion matrix
(truth x answer) per source, and checks:
  - at least 90% of the cases named correctly;
  - every none-control of (a) answered none;
  - at least 80% correct on (b);
  - on (c) a defensible answer (tests/truth/cases.py, REAL_*), never none;
  - every cause id named correctly on some case of the selection.
These are the whole suite's targets, which it does not meet today
(docs/diagnose.md, section 8, has its figures). Exit status 0 only when
every check passes; with --only or --subset gate, when every selected case
is correct: the gate (tests/truth/cases.py, GATE) is what CI runs, cases of
the CI subset from every source that the diagnosis answers correctly.

  python3 tests/diagnose_suite.py [TUBEDEM] [--subset ci|gate] [--jobs N]
      [--keep DIR] [--only ID[,ID...]] [--cache DIR] [--list]
      [--diagnose-args "ARGS"]

TUBEDEM: the program (default $TUBEDEM_BUILD_DIR/tubedem, else
build/release/tubedem). --jobs N runs N cases at once; each diagnosis then
gets TUBEDEM_JOBS = cores / N worker processes unless TUBEDEM_JOBS is set.
--keep DIR keeps the files, reports and a summary.json; --cache DIR reuses
generated files whose case, truth sources and (for source a) program are
unchanged. --subset ci: a fixed subset of 16 (every source and cause);
--subset gate: the cases of it that CI requires.
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from truth import cases as casemod  # noqa: E402
from truth import tubedem  # noqa: E402


def default_exe():
    b = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(HERE, "..", "build", "release"))
    return os.path.join(b, "tubedem")


def answer_of(report):
    """The diagnosis' answer as a frozenset: cause ids, {"none"} or
    {"unexplained"}; None when the report has no usable "causes"."""
    if report is None or not isinstance(report.get("causes"), list):
        return None
    causes = [str(c) for c in report["causes"]]
    if report.get("unexplained") is True and not causes:
        return frozenset({"unexplained"})
    return frozenset(causes) if causes else frozenset({"unexplained"})


def text(ans):
    return "(failed)" if ans is None else "+".join(sorted(ans))


def _hash_sources(exe_needed, exe):
    h = hashlib.sha256()
    tdir = os.path.join(HERE, "truth")
    for name in sorted(os.listdir(tdir)):
        if name.endswith(".py"):
            with open(os.path.join(tdir, name), "rb") as f:
                h.update(f.read())
    if exe_needed:
        with open(exe, "rb") as f:
            h.update(f.read())
    return h.hexdigest()


def run_case(case, exe, work, cache, diag_args, env):
    """Generate and diagnose one case; returns a result dict."""
    r = dict(id=case.id, source=case.source, label=case.label_text(), gen_s=0.0, diag_s=0.0,
             answer=None, correct=False, skipped=None, error=None, cached=False)
    d = os.path.join(work, case.id)
    os.makedirs(d, exist_ok=True)
    t0 = time.time()
    try:
        key = None
        if cache and case.source != "c":
            key = hashlib.sha256((json.dumps(case.spec(), sort_keys=True, default=str)
                                  + _hash_sources(case.source == "a", exe)).encode()).hexdigest()
            hit = os.path.join(cache, "%s-%s.csv" % (case.id, key[:16]))
            if os.path.exists(hit):
                path = os.path.join(d, case.id + ".csv")
                shutil.copyfile(hit, path)
                r["cached"] = True
        if not r["cached"]:
            path, _ = case.make(d, exe)
            if key:
                os.makedirs(cache, exist_ok=True)
                shutil.copyfile(path, os.path.join(cache, "%s-%s.csv" % (case.id, key[:16])))
    except tubedem.Refused as e:
        r["skipped"] = "requires %s (tubedem bend refused: %s)" % (
            ", ".join(case.requires) or "an extension", str(e).splitlines()[0][:160])
        return r
    except Exception as e:  # a truth or a program that fails is a finding, not a crash
        r["error"] = "generation: %r" % (e,)
        return r
    r["gen_s"] = time.time() - t0
    report = os.path.join(d, case.id + ".report.json")
    rep, dt, err = tubedem.diagnose(exe, path, report, diag_args, env=env)
    r["diag_s"] = dt
    if rep is None:
        r["error"] = "diagnose: " + err.strip().splitlines()[-1][:300] if err.strip() else \
            "diagnose: no report"
        return r
    ans = answer_of(rep)
    r["answer"] = sorted(ans) if ans is not None else None
    r["correct"] = ans is not None and case.correct(ans)
    return r


def confusion(results, source):
    rows = [r for r in results if r["source"] == source and not r["skipped"]]
    if not rows:
        return []
    labels = sorted({r["label"] for r in rows})
    answers = sorted({text(None if r["answer"] is None else frozenset(r["answer"]))
                      for r in rows})
    w = max(len(a) for a in labels + ["truth \\ answer"])
    cw = [max(len(a), 3) for a in answers]
    out = ["  %-*s  %s" % (w, "truth \\ answer", "  ".join("%*s" % (c, a)
                                                          for c, a in zip(cw, answers)))]
    for lab in labels:
        cnt = []
        for a in answers:
            n = sum(1 for r in rows if r["label"] == lab and
                    text(None if r["answer"] is None else frozenset(r["answer"])) == a)
            cnt.append(str(n) if n else ".")
        out.append("  %-*s  %s" % (w, lab, "  ".join("%*s" % (c, n) for c, n in zip(cw, cnt))))
    return out


def checks(results, selected, only, gate=False):
    """(list of (name, passed, detail)). gate: the regression gate, cases
    the diagnosis answers correctly: every one must stay correct (the whole
    suite's targets are for the whole suite)."""
    ran = [r for r in results if not r["skipped"]]
    out = []
    if only or gate:
        bad = [r["id"] for r in ran if not r["correct"]]
        out.append(("every selected case correct", not bad, ", ".join(bad) or "all"))
        return out
    n = len(ran)
    ok = sum(r["correct"] for r in ran)
    out.append((">= 90% named correctly overall", n > 0 and ok >= 0.9 * n,
                "%d of %d (%.0f%%)" % (ok, n, 100.0 * ok / max(n, 1))))
    an = [r for r in ran if r["source"] == "a" and r["label"] == "none"]
    bad = [r["id"] for r in an if r["answer"] != ["none"]]
    out.append(("every none-control of (a) answered none", bool(an) and not bad,
                "%d of %d%s" % (len(an) - len(bad), len(an), (": " + ", ".join(bad)) if bad
                                 else "")))
    bs = [r for r in ran if r["source"] == "b"]
    bok = sum(r["correct"] for r in bs)
    out.append((">= 80% correct on (b)", bool(bs) and bok >= 0.8 * len(bs),
                "%d of %d" % (bok, len(bs))))
    cs = [r for r in ran if r["source"] == "c"]
    bad = [r["id"] for r in cs if not r["correct"]]
    out.append(("(c) defensible, never none", bool(cs) and not bad,
                "%d of %d%s" % (len(cs) - len(bad), len(cs), (": " + ", ".join(bad)) if bad
                                 else "")))
    by_id = {c.id: c for c in selected}
    missing = []
    for cause in casemod.CAUSES:
        hidden_in = [r for r in ran if cause in by_id[r["id"]].hidden]
        if not hidden_in:
            continue
        if not any(r["correct"] and cause in (r["answer"] or []) for r in hidden_in):
            missing.append(cause)
    covered = {c for cs_ in selected for c in cs_.hidden}
    out.append(("every cause id named correctly on some case", not missing,
                "missing: " + ", ".join(missing) if missing else
                "all %d of the selection" % len(covered)))
    return out


def main():
    ap = argparse.ArgumentParser(description="blind suite of tubedem diagnose")
    ap.add_argument("exe", nargs="?", default=default_exe())
    ap.add_argument("--subset", choices=["all", "ci", "gate"], default="all")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--keep", metavar="DIR")
    ap.add_argument("--only", metavar="IDS")
    ap.add_argument("--cache", metavar="DIR")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    ap.add_argument("--diagnose-args", default="", help="extra arguments for tubedem diagnose")
    a = ap.parse_args()
    if a.jobs < 1:
        ap.error("--jobs %d: expected >= 1" % a.jobs)
    allc = casemod.all_cases()
    sel = [c for c in allc if a.subset == "all" or (c.ci if a.subset == "ci" else
                                                     c.id in casemod.GATE)]
    only = None
    if a.only:
        only = [s.strip() for s in a.only.split(",") if s.strip()]
        known = {c.id for c in allc}
        for s in only:
            if s not in known:
                ap.error("--only %s: no such case (see --list)" % s)
        sel = [c for c in allc if c.id in only]
    if a.list:
        for c in sel:
            print("%-18s %s  %-40s %s%s" % (c.id, c.source, c.label_text()[:40],
                                          "ci " if c.ci else "   ", c.note))
        return 0
    if not os.access(a.exe, os.X_OK):
        ap.error("%s: not an executable tubedem program" % a.exe)
    env = dict(os.environ)
    if a.jobs > 1 and "TUBEDEM_JOBS" not in env:
        env["TUBEDEM_JOBS"] = str(max(1, (os.cpu_count() or 2) // a.jobs))
    work = a.keep or tempfile.mkdtemp(prefix="diagnose-suite.")
    os.makedirs(work, exist_ok=True)
    diag_args = a.diagnose_args.split()
    print("blind suite: %d cases (%s), program %s, %d at once, work %s"
          % (len(sel), a.subset if not only else "--only", a.exe, a.jobs, work), flush=True)
    t0 = time.time()
    results = []
    try:
        with concurrent.futures.ProcessPoolExecutor(max_workers=a.jobs) as ex:
            futs = {ex.submit(run_case, c, a.exe, work, a.cache, diag_args, env): c for c in sel}
            for f in concurrent.futures.as_completed(futs):
                r = f.result()
                results.append(r)
                state = ("SKIP " + r["skipped"]) if r["skipped"] else \
                    ("ERROR " + r["error"]) if r["error"] else \
                    ("ok" if r["correct"] else "WRONG")
                print("  %-18s %s  truth %-34s answer %-34s gen %5.0f s%s  diagnose %5.0f s  %s"
                      % (r["id"], r["source"], r["label"][:34],
                         text(None if r["answer"] is None else frozenset(r["answer"]))[:34],
                         r["gen_s"], " (cached)" if r["cached"] else "", r["diag_s"], state),
                      flush=True)
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    order = {c.id: i for i, c in enumerate(sel)}
    results.sort(key=lambda r: order[r["id"]])
    print("\nconfusion matrix (truth x answer; c: real data, 'defensible' sets)")
    for src, name in (("a", "(a) tubedem's simulator"), ("b", "(b) the planar truth"),
                      ("c", "(c) real data")):
        lines = confusion(results, src)
        if lines:
            print(name)
            print("\n".join(lines))
    skipped = [r for r in results if r["skipped"]]
    for r in skipped:
        print("skipped %s: %s" % (r["id"], r["skipped"]))
    res = checks(results, sel, only, gate=(a.subset == "gate"))
    print("\nchecks:")
    for name, ok, detail in res:
        print("  %-46s %s  (%s)" % (name, "PASS" if ok else "FAIL", detail))
    wall = time.time() - t0
    print("wall time %.0f s; generation %.0f s, diagnosis %.0f s summed over cases"
          % (wall, sum(r["gen_s"] for r in results), sum(r["diag_s"] for r in results)))
    if a.keep:
        with open(os.path.join(work, "summary.json"), "w", encoding="utf-8") as f:
            json.dump(dict(results=results, checks=[dict(name=n, passed=o, detail=d)
                                                    for n, o, d in res], wall_s=wall), f,
                      indent=1)
    return 0 if all(ok for _, ok, _ in res) else 1


if __name__ == "__main__":
    sys.exit(main())
