"""Builds the tubedem package: the Python files, and tubedem/_cdef.h, the
declarations generated from the C headers (../include, or
TUBEDEM_INCLUDE_DIR), so that an installed package needs no headers.

TUBEDEM_BUNDLE_LIBRARY=PATH while building copies that libtubedem.so.0.MINOR
into the package, where the package finds it first after TUBEDEM_LIBRARY.
"""
import os
import re
import shutil
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))


def _include_dir():
    inc = os.environ.get("TUBEDEM_INCLUDE_DIR") or os.path.join(HERE, "..", "include")
    if not os.path.exists(os.path.join(inc, "tubedem", "tubedem.h")):
        sys.exit("setup.py: no tubedem/tubedem.h under %s: build from the tubedem source tree "
                 "or set TUBEDEM_INCLUDE_DIR to an installed include folder" % inc)
    return inc


def _version(inc):
    with open(os.path.join(inc, "tubedem", "version.h"), encoding="utf-8") as f:
        text = f.read()
    return ".".join(re.search(r"#define TUBEDEM_VERSION_%s (\d+)" % k, text).group(1)
                    for k in ("MAJOR", "MINOR", "PATCH"))


class BuildPy(build_py):
    def run(self):
        super().run()
        sys.path.insert(0, os.path.join(HERE, "tubedem"))
        import _headers  # the package's own generator, without importing the package

        out = os.path.join(self.build_lib, "tubedem")
        _headers.write(_include_dir(), os.path.join(out, "_cdef.h"))
        lib = os.environ.get("TUBEDEM_BUNDLE_LIBRARY")
        if lib:
            with open(os.path.join(out, "_cdef.h"), encoding="utf-8") as f:
                cdef = f.read()
            minor = re.search(r"#define TUBEDEM_VERSION_MINOR (\d+)", cdef).group(1)
            major = re.search(r"#define TUBEDEM_VERSION_MAJOR (\d+)", cdef).group(1)
            soname = "libtubedem.so.%s.%s" % (major, minor) if major == "0" else \
                "libtubedem.so.%s" % major
            shutil.copyfile(os.path.realpath(lib), os.path.join(out, soname))


setup(
    name="tubedem",
    version=_version(_include_dir()),
    description="DEM simulation of bendable tubes: Python binding of libtubedem (cffi)",
    packages=["tubedem"],
    python_requires=">=3.9",
    install_requires=["cffi", "numpy"],
    cmdclass={"build_py": BuildPy},
    zip_safe=False,
)
