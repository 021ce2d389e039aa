"""The exceptions the binding raises: one class per tubedem_status, each
carrying the library's own message (tubedem_error's, or the world's last
error), and also an instance of the matching Python built-in exception, so
that ``except ValueError`` catches a refused argument."""


class TubedemError(Exception):
    """A tubedem call failed.

    status: the tubedem_status code (negative int); status_name: its
    library description ("invalid argument"); message: the library's
    sentence naming the argument, its value and what was expected (the
    status description when the call gives none)."""

    def __init__(self, status, message, status_name=""):
        self.status = status
        self.status_name = status_name
        self.message = message
        super().__init__(message)


class InvalidArgumentError(TubedemError, ValueError):
    """TUBEDEM_E_INVALID: an argument is NULL, NaN, out of range, inconsistent."""


class OutOfMemoryError(TubedemError, MemoryError):
    """TUBEDEM_E_NOMEM."""


class UnsupportedError(TubedemError, NotImplementedError):
    """TUBEDEM_E_UNSUPPORTED: the object does not offer this operation."""


class ABIError(TubedemError):
    """TUBEDEM_E_ABI: a table's struct_size or abi_version is not one the library knows."""


class LockedError(TubedemError, RuntimeError):
    """TUBEDEM_E_LOCKED: the world is stepping (a change from a callback)."""


class UnstableError(TubedemError, ArithmeticError):
    """TUBEDEM_E_UNSTABLE: the time step exceeds the stable limit."""


class NumericError(TubedemError, ArithmeticError):
    """TUBEDEM_E_NUMERIC: a computation produced NaN or infinity; nothing was committed."""


class FileError(TubedemError, OSError):
    """TUBEDEM_E_IO: a file could not be opened, read or written."""

    def __init__(self, status, message, status_name=""):
        TubedemError.__init__(self, status, message, status_name)
        self.args = (message,)

    def __str__(self):
        return self.message


class ParseError(TubedemError, ValueError):
    """TUBEDEM_E_PARSE: a file's content is malformed (the message names file and line)."""


class StaleHandleError(TubedemError, LookupError):
    """TUBEDEM_E_STALE: a handle to an object that was removed."""


class CallbackStopError(TubedemError):
    """TUBEDEM_E_CALLBACK: a callback asked to stop (a Python exception in a
    callback is raised itself, with this as its context)."""


class ProgramError(TubedemError):
    """The `tubedem` program failed: status is its exit code (1 failure, 2
    usage), message what it wrote on stderr."""


class LibraryNotFoundError(ImportError):
    """libtubedem or its headers could not be found (the message says where
    the binding looked and how to point it at an installation)."""


_BY_STATUS = {
    -1: InvalidArgumentError,
    -2: OutOfMemoryError,
    -3: UnsupportedError,
    -4: ABIError,
    -5: LockedError,
    -6: UnstableError,
    -7: NumericError,
    -8: FileError,
    -9: ParseError,
    -10: StaleHandleError,
    -11: CallbackStopError,
}


def error_for(status, message, status_name=""):
    """The exception for a tubedem_status (TubedemError for a code this
    binding does not know, which a newer library may return)."""
    return _BY_STATUS.get(status, TubedemError)(status, message, status_name)
