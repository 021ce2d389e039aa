"""C structs from Python: def structs filled from keyword arguments, structs
read back as dicts, and numpy dtypes with the C layout, so that arrays of
library structs are seen through numpy without a copy.

A def struct is made by its _init function (the library's defaults, and
struct_size = the size the declarations give), then the keywords set its
fields by their C names: numbers, sequences for arrays, dicts for nested
structs. An unknown name is a TypeError that lists the fields.
"""
import numpy as np

from ._ffi import check, ffi, lib

_PRIMITIVES = {
    "double": "f8", "float": "f4", "int": "i4", "unsigned int": "u4", "int32_t": "i4",
    "uint32_t": "u4", "int64_t": "i8", "uint64_t": "u8", "size_t": "u%d" % ffi.sizeof("size_t"),
    "char": "S1", "unsigned char": "u1", "_Bool": "?", "long": "i%d" % ffi.sizeof("long"),
}

_dtypes = {}


def dtype(cname):
    """The numpy dtype of a C struct, field for field at the C offsets, with
    the C size (pointers as unsigned integers of their width). Cached."""
    if cname not in _dtypes:
        _dtypes[cname] = _dtype_of(ffi.typeof(cname))
    return _dtypes[cname]


def _dtype_of(ct):
    if ct.kind == "struct":
        names, formats, offsets = [], [], []
        for name, field in ct.fields:
            names.append(name)
            formats.append(_dtype_of(field.type))
            offsets.append(field.offset)
        return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                         "itemsize": ffi.sizeof(ct)})
    if ct.kind == "array":
        return np.dtype((_dtype_of(ct.item), (ct.length,)))
    if ct.kind in ("pointer", "function"):
        return np.dtype("u%d" % ffi.sizeof("void *"))
    if ct.kind == "enum":
        return np.dtype("i%d" % ffi.sizeof(ct))
    return np.dtype(_PRIMITIVES[ct.cname])


class _Owner:
    """An array interface that keeps the memory's owner alive, so that a
    numpy view of library memory cannot outlive it."""

    def __init__(self, interface, owner):
        self.__array_interface__ = interface
        self._owner = owner


def view(ptr, n, cname, owner, readonly=False):
    """A numpy array of n structs (or numbers) of type cname at ptr, without
    a copy. owner is whatever keeps the memory alive (an ffi.new buffer, or
    the Python object that owns library memory)."""
    dt = dtype(cname) if cname.startswith("tubedem_") else np.dtype(_PRIMITIVES[cname])
    if n == 0:
        return np.zeros(0, dt)
    address = int(ffi.cast("uintptr_t", ptr))
    interface = {"version": 3, "shape": (n,), "typestr": "|V%d" % dt.itemsize,
                 "descr": [("", "|V%d" % dt.itemsize)], "data": (address, readonly)}
    raw = np.asarray(_Owner(interface, owner))
    return raw.view(dt)


def fields(cname):
    return [name for name, _ in ffi.typeof(cname).fields]


def fill(ptr, values, keep=None):
    """Set the fields of the struct at ptr from a dict. Nested structs take
    dicts; pointer fields take cdata or objects with a ``_ptr`` (the
    binding's wrappers), which are appended to keep (the owner's list of
    what the C side references)."""
    ct = ffi.typeof(ptr).item
    known = dict(ct.fields)
    for name, value in values.items():
        if name not in known or name == "struct_size":
            raise TypeError("%s has no field '%s' (fields: %s)" %
                            (ct.cname, name, ", ".join(n for n in known if n != "struct_size")))
        ftype = known[name].type
        if ftype.kind == "struct":
            if not isinstance(value, dict):
                raise TypeError("%s.%s is a struct: give a dict of its fields" % (ct.cname, name))
            fill(ffi.addressof(ptr[0], name), value, keep)
            continue
        if ftype.kind == "pointer" and hasattr(value, "_ptr"):
            if keep is not None:
                keep.append(value)
            value = value._ptr
        elif ftype.kind == "pointer" and value is None:
            value = ffi.NULL
        try:
            setattr(ptr, name, value)
        except (TypeError, OverflowError, IndexError) as e:
            raise TypeError("%s.%s = %r: %s" % (ct.cname, name, value, e)) from None


def new_def(cname, values=None, keep=None, init=None):
    """A new def struct: `init` (default <cname>_init) with the size the
    declarations give, then values."""
    ptr = ffi.new(cname + " *")
    check((init or getattr(lib, cname + "_init"))(ptr, ffi.sizeof(cname)))
    if values:
        fill(ptr, values, keep)
    return ptr


def to_dict(obj):
    """A struct (cdata) as a dict of Python values: arrays as lists, nested
    structs as dicts, pointers as cdata."""
    ct = ffi.typeof(obj)
    if ct.kind == "pointer":
        obj, ct = obj[0], ct.item
    out = {}
    for name, field in ct.fields:
        value = getattr(obj, name)
        kind = field.type.kind
        if kind == "struct":
            value = to_dict(value)
        elif kind == "array":
            if field.type.item.kind == "struct":
                value = [to_dict(v) for v in value]
            elif field.type.item.kind == "array":
                value = [list(v) for v in value]
            else:
                value = list(value)
        out[name] = value
    return out
