"""fit and diagnose: the calibration and the diagnosis of the `tubedem`
program (src/cli), which links NLopt; the library does not hold them, so
these functions run the program as a subprocess with --json and return its
JSON report as a dict. They need the program installed (CMake's install,
TUBEDEM_BUILD_CLI with NLopt) or pointed at.

The program is looked for in this order:
  1. TUBEDEM_PROGRAM: the program file;
  2. the bindir CMake installed the package with (_install.py);
  3. beside the library the binding loaded (a build folder holds both);
  4. `tubedem` on PATH.
A failure (exit status 1, 2 for a usage error) raises ProgramError with
the program's own message (its stderr) and the exit status.
"""
import json
import os
import shutil
import subprocess
import tempfile

from . import _ffi
from .bend import Model
from .errors import ProgramError

_EXIT = {0: "success", 1: "failure (a file, a simulation)", 2: "usage error"}


def program_path():
    """The `tubedem` program this package runs, or ProgramError saying where
    it looked."""
    tried = []
    env = os.environ.get("TUBEDEM_PROGRAM")
    if env:
        if os.access(env, os.X_OK):
            return env
        raise ProgramError(-1, "TUBEDEM_PROGRAM=%s: not an executable file" % env)
    _, bindir = _ffi._installed_dirs()
    for d in filter(None, (bindir, os.path.dirname(os.path.abspath(_ffi.LIBRARY_PATH))
                           if os.sep in _ffi.LIBRARY_PATH else None)):
        p = os.path.join(d, "tubedem")
        if os.access(p, os.X_OK) and os.path.isfile(p):
            return p
        tried.append(p)
    p = shutil.which("tubedem")
    if p:
        return p
    tried.append("tubedem on PATH")
    raise ProgramError(-1, "the program tubedem was not found (tried %s): build it "
                           "(TUBEDEM_BUILD_CLI, needs NLopt) or set TUBEDEM_PROGRAM" %
                       ", ".join(tried))


def run(*args, check=True, timeout=None):
    """Run `tubedem ARGS...`; returns the subprocess.CompletedProcess (text
    stdout and stderr). With check, a non-zero exit raises ProgramError."""
    argv = [program_path()] + [os.fspath(a) if isinstance(a, os.PathLike) else str(a)
                               for a in args]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    if check and p.returncode != 0:
        raise ProgramError(p.returncode, "%s: exit %d, %s:\n%s" % (
            " ".join(argv[1:3]), p.returncode, _EXIT.get(p.returncode, "failure"),
            p.stderr.strip()))
    return p


def _options(opts):
    out = []
    for key, value in opts.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            out.append(flag)
        elif isinstance(value, (list, tuple)):
            out += [flag, ",".join(str(v) for v in value)]
        else:
            out += [flag, value]
    return out


def _report(command, path, output, options, timeout):
    with tempfile.TemporaryDirectory(prefix="tubedem-") as tmp:
        js = os.path.join(tmp, "report.json")
        model_path = os.fspath(output) if output is not None else os.path.join(tmp, "out.model")
        args = [command, path, "-o", model_path, "--json", js, "--quiet"] + _options(options)
        p = run(*args, timeout=timeout)
        with open(js, encoding="utf-8") as f:
            report = json.load(f)
        report["model_file"] = Model.read(model_path)
        report["stdout"] = p.stdout
    return report


def fit(path, output=None, *, seed=None, starts=None, evals=None, locals=None, start=None,
        timeout=None):
    """Calibrate the six bending parameters to every test of a measurement
    file: runs `tubedem fit PATH --json` (see `tubedem fit --help`) and
    returns its JSON report as a dict, plus "model_file" (the fitted Model)
    and "stdout" (the program's printed summary). output: where the model
    file goes (default: a temporary file, read back into "model_file").
    seed, starts, evals, locals, start (a model file): the program's options.
    TUBEDEM_JOBS sets the number of worker processes, as for the program."""
    return _report("fit", path, output, dict(seed=seed, starts=starts, evals=evals,
                                              locals=locals, start=start), timeout)


def diagnose(path, output=None, *, plots=None, only=None, max_causes=None, seed=None,
             starts=None, evals=None, locals=None, ext_evals=None, heldout_evals=None,
             timeout=None):
    """Fit, analyse the residuals and name the cause: runs `tubedem diagnose
    PATH --json` (see `tubedem diagnose --help`) and returns its JSON report
    as a dict (causes, unexplained, tests, population, ...), plus
    "model_file" (the extended Model) and "stdout". only: a list of
    candidate ids; plots: a folder for the program's PNG plots (gnuplot)."""
    return _report("diagnose", path, output,
                   dict(plots=plots, only=only, max_causes=max_causes, seed=seed, starts=starts,
                        evals=evals, locals=locals, ext_evals=ext_evals,
                        heldout_evals=heldout_evals), timeout)
