"""The declarations the binding gives cffi are the headers': generated from
include/tubedem/*.h, checked here against the C compiler and the library.

- every struct's size and every field's offset as cffi lays them out equal
  the compiler's (a C program generated from the declarations, built with
  TUBEDEM_CC, else cc, against the headers), and every integer constant and
  enumerator has the compiler's value: a header the generator misread fails;
- every function the headers declare TUBEDEM_API is declared to cffi and
  resolves in the library (only the va_list one is left out);
- a _cdef.h that a build made (CMake's, in TUBEDEM_BUILD_DIR/python) is
  what the current headers give: a header changed without a rebuild fails.
"""
import os
import re
import shutil
import subprocess

import pytest

import tubedem
from tubedem import _headers
from tubedem._ffi import CDEF, ffi, lib

from conftest import SOURCE

INCLUDE = os.path.join(SOURCE, "include")


def _structs():
    typedefs, _, _ = ffi.list_types()
    return sorted(n for n in typedefs if n.startswith("tubedem_") and ffi.typeof(n).kind == "struct"
                  and ffi.typeof(n).fields is not None)


def _int_constants():
    names = re.findall(r"^#define (TUBEDEM_\w+) -?\d+$", CDEF, flags=re.M)
    typedefs, _, _ = ffi.list_types()
    for n in typedefs:
        t = ffi.typeof(n)
        if t.kind == "enum":
            names += list(t.relements)
    for m in re.finditer(r"enum\s*\{([^}]*)\}", CDEF):  # anonymous enums
        names += re.findall(r"(TUBEDEM_\w+)\s*=", m.group(1))
    return sorted(set(names) - {"TUBEDEM_VERSION_NUMBER"})


def test_layout_and_constants_match_the_compiler(tmp_path):
    cc = os.environ.get("TUBEDEM_CC") or shutil.which("cc")
    if not cc:
        pytest.skip("no C compiler (set TUBEDEM_CC)")
    lines = ['#include <stddef.h>', '#include <stdio.h>', '#include "tubedem/tubedem.h"',
             "int main(void) {"]
    expect = []
    for s in _structs():
        lines.append('  printf("%%zu\\n", sizeof(%s));' % s)
        expect.append(("sizeof(%s)" % s, ffi.sizeof(s)))
        for name, field in ffi.typeof(s).fields:
            lines.append('  printf("%%zu\\n", offsetof(%s, %s));' % (s, name))
            expect.append(("offsetof(%s, %s)" % (s, name), field.offset))
    for c in _int_constants():
        lines.append('  printf("%%lld\\n", (long long)(%s));' % c)
        expect.append((c, getattr(lib, c)))
    lines += ["  return 0;", "}"]
    src = tmp_path / "layout.c"
    src.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "layout"
    subprocess.run([cc, "-std=c11", "-I", INCLUDE, str(src), "-o", str(exe)], check=True)
    got = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    assert len(got) == len(expect)
    wrong = ["%s: cffi %d, C %s" % (what, v, g) for (what, v), g in zip(expect, got) if v != int(g)]
    assert not wrong, "\n".join(wrong)
    assert len(_structs()) >= 40 and len(expect) > 400  # the check covered the headers


def test_every_api_function_is_declared_and_resolves():
    names = set()
    for h in os.listdir(os.path.join(INCLUDE, "tubedem")):
        with open(os.path.join(INCLUDE, "tubedem", h), encoding="utf-8") as f:
            text = f.read()
        names |= set(re.findall(r"TUBEDEM_API[^;(]*?\b(tubedem_\w+)\s*\(", text))
    assert len(names) > 150
    left_out = {"tubedem_file_vprintf"}  # takes a va_list, which ABI mode cannot build
    missing = [n for n in sorted(names - left_out) if not hasattr(lib, n)]
    assert not missing, "declared in the headers, not to cffi or not in the library: %s" % missing
    assert not hasattr(lib, "tubedem_file_vprintf")


def test_built_cdef_is_current():
    build = os.environ.get("TUBEDEM_BUILD_DIR")
    built = os.path.join(build, "python", "tubedem", "_cdef.h") if build else None
    if not built or not os.path.exists(built):
        pytest.skip("no _cdef.h built by CMake (TUBEDEM_INSTALL_PYTHON=OFF)")
    with open(built, encoding="utf-8") as f:
        text, floats = _headers.parse_written(f.read())
    now_text, now_floats = _headers.read(INCLUDE)
    assert floats == now_floats
    # write() puts a comment and the floating constants before the declarations
    assert text.endswith(now_text), "the built _cdef.h differs from include/tubedem/*.h: rebuild"
    assert tubedem.constants["TUBEDEM_BEND_MAX_SAMPLES"] == 1e9
