# The Python package tubedem, installed by CMake (option TUBEDEM_INSTALL_PYTHON):
# python/tubedem/*.py, the declarations generated from include/tubedem/*.h
# (_cdef.h, made at build time, so that a header the generator cannot read
# fails the build), and _install.py, which tells the package where the
# library and the program were installed, relative to itself (so that
# `cmake --install --prefix DIR` works for any DIR).
#
# TUBEDEM_PYTHON_SITEDIR (relative to the prefix, or absolute) is where the
# package goes: by default the folder the interpreter searches under a
# prefix of /usr/local on Debian (lib/python3.X/dist-packages), else
# lib/python3.X/site-packages. For another prefix, add that folder to
# PYTHONPATH.

find_package(Python3 COMPONENTS Interpreter)
if(EXISTS /usr/bin/python3)
  set(_tubedem_py_default /usr/bin/python3)
elseif(Python3_EXECUTABLE)
  set(_tubedem_py_default "${Python3_EXECUTABLE}")
endif()
set(TUBEDEM_PYTHON "${_tubedem_py_default}" CACHE FILEPATH "Python used for the package and tests")
if(NOT TUBEDEM_PYTHON)
  message(FATAL_ERROR "tubedem: TUBEDEM_INSTALL_PYTHON is ON but no python3 was found")
endif()

execute_process(
  COMMAND "${TUBEDEM_PYTHON}" -c
    "import sys, sysconfig; v = '%d.%d' % sys.version_info[:2]; p = sysconfig.get_path('purelib'); print('lib/python%s/%s' % (v, 'dist-packages' if 'dist-packages' in p else 'site-packages'))"
  OUTPUT_VARIABLE _tubedem_site OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _tubedem_site_rc)
if(NOT _tubedem_site_rc EQUAL 0)
  message(FATAL_ERROR "tubedem: ${TUBEDEM_PYTHON} could not say its site folder")
endif()
set(TUBEDEM_PYTHON_SITEDIR "${_tubedem_site}" CACHE STRING
    "Where the Python package is installed (relative to the prefix, or absolute)")

set(_pkg "${CMAKE_CURRENT_BINARY_DIR}/tubedem")
file(GLOB _tubedem_py_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tubedem/*.py")
file(GLOB _tubedem_headers CONFIGURE_DEPENDS "${TUBEDEM_SOURCE_DIR}/include/tubedem/*.h")
add_custom_command(
  OUTPUT "${_pkg}/_cdef.h"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${_pkg}"
  COMMAND "${TUBEDEM_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/tubedem/_headers.py"
          "${TUBEDEM_SOURCE_DIR}/include" "${_pkg}/_cdef.h"
  DEPENDS ${_tubedem_headers} "${CMAKE_CURRENT_SOURCE_DIR}/tubedem/_headers.py"
  COMMENT "tubedem: the Python package's declarations from include/tubedem/*.h"
  VERBATIM)
add_custom_target(tubedem_python_cdef ALL DEPENDS "${_pkg}/_cdef.h")

# Paths from the installed package folder to the library and the program.
foreach(_kind LIBDIR BINDIR)
  set(_to "${CMAKE_INSTALL_${_kind}}")
  if(IS_ABSOLUTE "${TUBEDEM_PYTHON_SITEDIR}" OR IS_ABSOLUTE "${_to}")
    set(_tubedem_py_${_kind} "${CMAKE_INSTALL_FULL_${_kind}}")
  else()
    file(RELATIVE_PATH _tubedem_py_${_kind}
         "/prefix/${TUBEDEM_PYTHON_SITEDIR}/tubedem" "/prefix/${_to}")
  endif()
endforeach()
file(WRITE "${_pkg}/_install.py"
     "# written by CMake's install of tubedem: where the library and the program are,\n"
     "# relative to this folder\n"
     "LIBDIR = \"${_tubedem_py_LIBDIR}\"\n"
     "BINDIR = \"${_tubedem_py_BINDIR}\"\n")

install(FILES ${_tubedem_py_sources} "${_pkg}/_cdef.h" "${_pkg}/_install.py"
        DESTINATION "${TUBEDEM_PYTHON_SITEDIR}/tubedem")
