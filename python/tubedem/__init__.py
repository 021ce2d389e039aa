"""tubedem from Python: a thin binding of libtubedem's C ABI through cffi's
ABI mode (no compiler needed), with numpy arrays of the library's structs.

    import tubedem
    r = tubedem.bend(table2=0, accelerated=True, max_travel=0.01)
    print(r.result["peak_force"], r.samples["force"].max())

What it offers (docs/python.md is the guide):
  World, Tube, Element         worlds, tubes, machine elements, stepping,
                               per-step callbacks, state and checkpoints
  JointLaw, ContactModel       built-in laws by name, or laws written in Python
  bend, bend_def, table2_label the three-point bending test (bend.h)
  Measurement, Model           measurement and model files
  fit, diagnose                the program's calibration and diagnosis
                               (runs `tubedem`, returns its JSON report)
  host.TubeModel               host-driven stepping on arrays you own
  dtype(name)                  the numpy dtype of a C struct
  errors.*                     one exception class per tubedem_status

The library is found through TUBEDEM_LIBRARY (the file or its folder),
then next to the package, then the system's loader (see tubedem._ffi).
"""
from . import errors, host
from ._ffi import ffi, lib, LIBRARY_PATH, FLOATS as _FLOATS
from ._structs import dtype, to_dict
from .bend import BendResult, Measurement, Model, bend, bend_def, extension_names, table2_label
from .errors import TubedemError
from .laws import ContactModel, JointLaw, apply_moment, bending_params, joint_def
from .program import diagnose, fit, program_path
from .program import run as run_program
from .world import Element, Tube, World

__version__ = ffi.string(lib.tubedem_version()).decode()

#: The floating-point macros of the headers (TUBEDEM_BEND_MAX_SAMPLES, ...),
#: which cffi's declarations cannot carry.
constants = dict(_FLOATS)

__all__ = [
    "World", "Tube", "Element", "JointLaw", "ContactModel", "apply_moment", "bending_params",
    "joint_def", "bend", "bend_def", "BendResult", "table2_label", "Measurement", "Model",
    "extension_names", "fit", "diagnose", "program_path", "run_program", "dtype", "to_dict",
    "errors", "host", "TubedemError", "ffi", "lib", "LIBRARY_PATH", "constants", "__version__",
]
