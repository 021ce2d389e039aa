"""Loading libtubedem through cffi's ABI mode: the declarations, the shared
library, the check of its version, and the status-to-exception helper.

The declarations come from the public headers (_headers.py): the _cdef.h
the package was built with, or, used from a source tree, the headers
beside it. The library is the shared object of the same ABI
(libtubedem.so.0.MINOR while in 0.x), looked for in this order:

  1. TUBEDEM_LIBRARY: the library file, or the folder that holds it (when
     set, nothing else is tried);
  2. next to the package: a copy inside the package folder (`pip install`
     with TUBEDEM_LIBRARY set while building puts one there), then the
     library folder CMake installed the package with (_install.py, written
     by `cmake --install` with TUBEDEM_INSTALL_PYTHON=ON);
  3. the system's loader (LD_LIBRARY_PATH, ld.so.cache).

A library of another ABI (a different minor version in 0.x) is refused:
its structs may differ from the declarations.
"""
import os
import re
import sys
import threading

import cffi

from . import _headers
from .errors import LibraryNotFoundError, error_for

_HERE = os.path.dirname(os.path.abspath(__file__))


def _read_cdef():
    built = os.path.join(_HERE, "_cdef.h")
    if os.path.exists(built):
        with open(built, encoding="utf-8") as f:
            return _headers.parse_written(f.read()), built
    tried = [built]
    for inc in (os.environ.get("TUBEDEM_INCLUDE_DIR"), os.path.join(_HERE, "..", "..", "include")):
        if inc and os.path.exists(os.path.join(inc, "tubedem", "tubedem.h")):
            return _headers.read(inc), os.path.join(inc, "tubedem")
        if inc:
            tried.append(os.path.join(inc, "tubedem", "tubedem.h"))
    raise LibraryNotFoundError(
        "tubedem: the package has no declarations (%s): install it with "
        "`pip install ./python` or CMake's TUBEDEM_INSTALL_PYTHON, or set "
        "TUBEDEM_INCLUDE_DIR to the folder holding tubedem/tubedem.h" % ", ".join(tried))


(CDEF, FLOATS), CDEF_SOURCE = _read_cdef()
ffi = cffi.FFI()
ffi.cdef(CDEF)

ABI = tuple(int(re.search(r"^#define TUBEDEM_VERSION_%s (\d+)$" % part, CDEF, re.M).group(1))
            for part in ("MAJOR", "MINOR"))


def _soname():
    major, minor = ABI
    version = "%d.%d" % ABI if major == 0 else "%d" % major
    if sys.platform == "darwin":
        return "libtubedem.%s.dylib" % version
    return "libtubedem.so.%s" % version


SONAME = _soname()


def _installed_dirs():
    """(libdir, bindir) that CMake's install recorded, or (None, None)."""
    try:
        from . import _install
    except ImportError:
        return None, None
    return (os.path.normpath(os.path.join(_HERE, _install.LIBDIR)),
            os.path.normpath(os.path.join(_HERE, _install.BINDIR)))


def _candidates():
    env = os.environ.get("TUBEDEM_LIBRARY")
    if env:
        # the variable is an order: nothing else is tried when it is set
        yield "TUBEDEM_LIBRARY", os.path.join(env, SONAME) if os.path.isdir(env) else env
        return
    yield "next to the package", os.path.join(_HERE, SONAME)
    libdir, _ = _installed_dirs()
    if libdir:
        yield "the CMake install", os.path.join(libdir, SONAME)
    yield "the system's loader", SONAME


def _load():
    tried = []
    for how, path in _candidates():
        if os.sep in path and not os.path.exists(path):
            tried.append("%s (%s): no such file" % (path, how))
            continue
        try:
            lib = ffi.dlopen(path)
        except OSError as e:
            tried.append("%s (%s): %s" % (path, how, e))
            continue
        number = lib.tubedem_version_number()
        if (number // 10000, number // 100 % 100) != ABI:
            found = ffi.string(lib.tubedem_version()).decode()
            tried.append("%s (%s): version %s, but this binding is for %d.%d" %
                         ((path, how, found) + ABI))
            continue
        return lib, path
    raise LibraryNotFoundError(
        "tubedem: cannot load %s; tried:\n  %s\nSet TUBEDEM_LIBRARY to the library file (or its "
        "folder)" % (SONAME, "\n  ".join(tried)))


lib, LIBRARY_PATH = _load()

# cffi resolves a function on its first use under a lock that is not
# reentrant; a finalizer (__del__) that ran the first use of a destroy
# function while the garbage collector had interrupted cffi's own work
# would deadlock. The functions finalizers call are resolved here, once.
for _name in ("tubedem_world_destroy", "tubedem_joint_law_destroy",
              "tubedem_contact_model_destroy", "tubedem_measurement_destroy"):
    getattr(lib, _name)


def text(ptr):
    """A C string as str (None for NULL); bytes that are not UTF-8 are replaced."""
    if ptr == ffi.NULL:
        return None
    return ffi.string(ptr).decode("utf-8", "replace")


def path_arg(path):
    """A file name for the library: bytes in the file system's encoding."""
    return os.fsencode(os.fspath(path))


def new_error():
    return ffi.new("tubedem_error *")


def raise_for(status, err=None, message=None):
    """Raise the exception of a failed status, with err's message (a
    tubedem_error * the call filled), else message, else the status's
    own description."""
    name = text(lib.tubedem_status_string(status))
    if err is not None and err.status == status and err.message[0] != b"\0":
        message = text(err.message)
    raise error_for(status, message or name, name)


_deferred = threading.local()


def defer(exc):
    """Keep an exception raised inside a callback from C (which cannot
    carry it) for the next check() on this thread; the first one wins."""
    if getattr(_deferred, "exc", None) is None:
        _deferred.exc = exc


def take_deferred():
    exc = getattr(_deferred, "exc", None)
    _deferred.exc = None
    return exc


def check(status, err=None, message=None):
    """Raise for a failed status; an exception a Python callback raised
    during the call is raised first, whatever the status (the library's
    error, if any, as its cause)."""
    exc = take_deferred()
    if exc is not None:
        if status != lib.TUBEDEM_OK:
            try:
                raise_for(status, err, message)
            except Exception as lib_error:
                raise exc from lib_error
        raise exc
    if status != lib.TUBEDEM_OK:
        raise_for(status, err, message)
