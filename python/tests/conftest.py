"""pytest set-up of the binding's tests: the package from this source tree
(python/), the library from TUBEDEM_LIBRARY (ctest sets it to the build's
libtubedem.so.0.MINOR), the program from TUBEDEM_PROGRAM when it was built.
Run by hand from the source tree:

    TUBEDEM_LIBRARY=build/release TUBEDEM_PROGRAM=build/release/tubedem \\
        python3 -m pytest -q python/tests
"""
import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "python"))


def program_or_skip():
    """The program's path; skipped (not failed) only when it was not built,
    which ctest knows: it registers these tests only with the program."""
    import tubedem

    try:
        return tubedem.program_path()
    except tubedem.errors.ProgramError as e:
        pytest.skip(str(e))
