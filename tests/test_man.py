#!/usr/bin/env python3
"""The man page tubedem.1, generated from the program's --help by help2man
(CMakeLists.txt, cmake/tubedem-man.cmake): it renders without warnings,
has a section per subcommand with every option that subcommand's --help
lists, and the exit status section agrees with what the program returns."""
import os
import re
import shutil
import subprocess
import sys

BUILD = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "build"))
EXE = os.path.join(BUILD, "tubedem")
PAGE = os.path.join(BUILD, "tubedem.1")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def main():
    if not os.path.exists(EXE):
        print("no", EXE)
        return 1
    if not os.path.exists(PAGE):
        if shutil.which("help2man") is None:
            print("test_man: skipped: help2man is not installed, so no man page was built")
            return 0
        print("no", PAGE, "although help2man is installed")
        return 1
    with open(PAGE, encoding="utf-8") as f:
        troff = f.read()
    check(troff.startswith(".\\\"") or ".TH TUBEDEM 1" in troff, "a .TH line")
    env = dict(os.environ, MANWIDTH="100", LC_ALL="C.UTF-8")
    if shutil.which("man"):
        p = subprocess.run(["man", "--warnings", "-l", PAGE], capture_output=True, text=True,
                           env=env, timeout=60)
        check(p.returncode == 0 and not p.stderr.strip(), "man -l renders without warnings: "
              + p.stderr.strip()[:300])
        text = p.stdout
    else:
        text = troff.replace("\\-", "-")
    main_help = subprocess.run([EXE, "--help"], capture_output=True, text=True).stdout
    commands = re.findall(r"^  ([a-z]+)  ", main_help.split("commands:", 1)[1], flags=re.M)
    check(len(commands) >= 4, "commands read from --help: %s" % commands)
    for cmd in commands:
        check(("COMMAND " + cmd.upper()) in text, "a section for " + cmd)
        help_ = subprocess.run([EXE, cmd, "--help"], capture_output=True, text=True).stdout
        section = text.split("COMMAND " + cmd.upper(), 1)[-1]
        for opt in sorted(set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", help_))):
            check(opt in section, "%s %s in the page" % (cmd, opt))
    check("EXIT STATUS" in text, "an EXIT STATUS section")
    # the codes the page gives are those the program returns
    p = subprocess.run([EXE, "bend", "--frobnicate"], capture_output=True, text=True)
    check(p.returncode == 2, "usage error: exit 2 (got %d)" % p.returncode)
    p = subprocess.run([EXE, "fit", os.path.join(BUILD, "no-such-file.csv")],
                       capture_output=True, text=True)
    check(p.returncode == 1, "unreadable file: exit 1 (got %d)" % p.returncode)
    status = text.split("EXIT STATUS", 1)[1]
    check(re.search(r"\b1\s+a\s+failure", status) and re.search(r"\b2\s+a\s+usage\s+error", status),
          "exit status 1 and 2 described")
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    print("man page OK: %d commands" % len(commands))
    return 0


if __name__ == "__main__":
    sys.exit(main())
