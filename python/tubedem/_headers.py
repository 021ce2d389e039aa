"""The public C headers turned into declarations that cffi's cdef() reads.

The binding's declarations are not written by hand: they are read from
include/tubedem/*.h, so that they cannot drift from the library they
describe. cffi parses C declarations but not the preprocessor, so this
module does the preprocessor's work for tubedem's own headers only: it
inlines the "tubedem/..." includes (once each), drops the system ones,
comments and the C++ guards, decides the #if blocks with the platform
macros of a non-Windows caller that is not building the library (so
TUBEDEM_API and TUBEDEM_PRINTF come out empty), keeps the integer #defines
as cffi constants and collects the floating ones for Python.

It runs when the package is built (setup.py, CMake's install), and when the
package is used from a source tree, where the headers sit beside it.

Only the one function that takes a va_list (tubedem_file_vprintf) is left
out: cffi's ABI mode cannot build a va_list.
"""
import os
import re

# Undefined for the caller the binding is: not Windows, not the library's
# own build, not C++, and __GNUC__ left undefined so that no attribute
# survives (cffi reads plain C).
_UNDEFINED = {"_WIN32", "__GNUC__", "__cplusplus", "TUBEDEM_BUILDING", "TUBEDEM_SHARED"}

_INT_TOKEN = re.compile(r"\s*(?:((?:0[xX][0-9a-fA-F]+|\d+)[uUlL]*)(?![.eE\w])|(<<|>>|[()|&^+*/%~-]))")
_FLOAT_LITERAL = re.compile(r"^[0-9.]+(?:[eE][-+]?\d+)?$")


class HeaderError(Exception):
    """A header holds preprocessor text this module does not understand."""


def _strip_comments(text):
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def _int_value(expr, known):
    """The value of an integer constant expression of literals and the integer
    macros already known, or None (a float, a string, anything else)."""
    expr = re.sub(r"\b[A-Za-z_]\w*\b",
                  lambda m: str(known[m.group(0)]) if m.group(0) in known else m.group(0), expr)
    pos, tokens = 0, []
    while pos < len(expr):
        m = _INT_TOKEN.match(expr, pos)
        if not m:
            if expr[pos:].strip():
                return None
            break
        tokens.append(re.sub(r"[uUlL]+$", "", m.group(1)) if m.group(1) else m.group(2))
        pos = m.end()
    if not any(t[0].isdigit() for t in tokens):
        return None
    try:  # only integer literals and C's integer operators reach eval
        return int(eval(" ".join(t.replace("/", "//") for t in tokens), {"__builtins__": {}}))
    except Exception:
        return None


class _Preprocessor:
    def __init__(self, include_dir):
        self.include_dir = include_dir
        self.seen = set()
        self.defined = {}         # name -> replacement text (object-like macros)
        self.functions = set()    # function-like macros (expanded to nothing)
        self.int_constants = {}   # name -> int
        self.float_constants = {}  # name -> float
        self.out = []

    def condition(self, expr, where):
        def repl(m):
            name = m.group(1) or m.group(2)
            return "1" if name in self.defined or name in self.functions else "0"

        e = re.sub(r"defined\s*\(\s*(\w+)\s*\)|defined\s+(\w+)", repl, expr)
        e = e.replace("&&", " and ").replace("||", " or ")
        e = re.sub(r"!(?!=)", " not ", e)
        if not re.fullmatch(r"[\s01()andornt]*", e):
            raise HeaderError("%s: #if %s: only defined() tests are understood" % (where, expr))
        return bool(eval(e, {"__builtins__": {}}))

    def include(self, name):
        if name in self.seen:
            return
        self.seen.add(name)
        path = os.path.join(self.include_dir, name)
        with open(path, encoding="utf-8") as f:
            text = _strip_comments(f.read())
        text = text.replace("\\\n", " ")
        stack = []  # (this branch is taken, a branch of this #if was taken)
        for lineno, line in enumerate(text.split("\n"), 1):
            where = "%s:%d" % (path, lineno)
            s = line.strip()
            active = all(taken for taken, _ in stack)
            if s.startswith("#"):
                d = s[1:].strip()
                word = d.split(None, 1)[0] if d else ""
                rest = d[len(word):].strip()
                if word in ("ifdef", "ifndef"):
                    is_def = rest in self.defined or rest in self.functions
                    if rest in _UNDEFINED:
                        is_def = False
                    taken = is_def if word == "ifdef" else not is_def
                    stack.append((taken, taken))
                elif word == "if":
                    taken = self.condition(rest, where)
                    stack.append((taken, taken))
                elif word == "elif":
                    _, done = stack.pop()
                    taken = not done and self.condition(rest, where)
                    stack.append((taken, done or taken))
                elif word == "else":
                    _, done = stack.pop()
                    stack.append((not done, True))
                elif word == "endif":
                    stack.pop()
                elif not active:
                    continue
                elif word == "include":
                    m = re.match(r'"tubedem/([\w.]+)"', rest)
                    if m:
                        self.include(m.group(1))
                    elif not rest.startswith("<"):
                        raise HeaderError("%s: #include %s" % (where, rest))
                elif word == "define":
                    self.define(rest)
                else:
                    raise HeaderError("%s: #%s is not understood" % (where, word))
                continue
            if active and s:
                self.out.append(self.expand(line))
        if stack:
            raise HeaderError("%s: unterminated #if" % path)

    def define(self, rest):
        m = re.match(r"(\w+)\(([^)]*)\)\s*(.*)$", rest)
        if m:  # function-like: only attribute macros, expanded to nothing
            self.functions.add(m.group(1))
            return
        parts = rest.split(None, 1)
        name, value = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        self.defined[name] = value
        iv = _int_value(value, self.int_constants)
        if iv is not None:
            self.int_constants[name] = iv
        elif _FLOAT_LITERAL.match(value):
            self.float_constants[name] = float(value)

    def expand(self, line):
        for name in self.functions:
            line = re.sub(r"\b%s\s*\([^)]*\)" % name, "", line)
        for name, value in self.defined.items():
            if value == "" and name in line:
                line = re.sub(r"\b%s\b" % name, "", line)
        return line


def _drop_va_list(text):
    """Remove the declarations that mention va_list (from the previous ';' to theirs)."""
    return re.sub(r"[^;]*\bva_list\b[^;]*;", "", text)


def read(include_dir):
    """(cdef text, {name: float}) from include_dir/tubedem/tubedem.h."""
    pp = _Preprocessor(os.path.join(include_dir, "tubedem"))
    pp.include("tubedem.h")
    defines = "".join("#define %s %d\n" % kv for kv in sorted(pp.int_constants.items()))
    return defines + _drop_va_list("\n".join(pp.out)) + "\n", dict(pp.float_constants)


def write(include_dir, path):
    """Write the cdef text and the floating constants to path (_cdef.h)."""
    text, floats = read(include_dir)
    with open(path, "w", encoding="utf-8") as f:
        f.write("/* generated from include/tubedem/*.h by tubedem/_headers.py: do not edit */\n")
        for k, v in sorted(floats.items()):
            f.write("/* float %s %r */\n" % (k, v))
        f.write(text)


def parse_written(text):
    """(cdef text, floats) from a file write() made."""
    floats = {}
    for m in re.finditer(r"^/\* float (\w+) (\S+) \*/$", text, flags=re.M):
        floats[m.group(1)] = float(m.group(2))
    return text, floats


if __name__ == "__main__":  # python3 _headers.py INCLUDE_DIR OUT: what CMake's install runs
    import sys

    if len(sys.argv) != 3:
        sys.exit("usage: _headers.py INCLUDE_DIR OUT (writes the cdef of INCLUDE_DIR/tubedem/*.h)")
    write(sys.argv[1], sys.argv[2])
