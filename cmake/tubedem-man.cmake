# The man page's include file for help2man: one section per subcommand
# holding that subcommand's --help as the program prints it, and the exit
# status. The commands are read from `tubedem --help` ("commands:" block),
# so a new subcommand is in the page without an edit here.
#
#   cmake -DPROGRAM=path/to/tubedem -DOUT=tubedem.h2m -P cmake/tubedem-man.cmake
if(NOT PROGRAM OR NOT OUT)
  message(FATAL_ERROR "tubedem-man.cmake: give -DPROGRAM=... -DOUT=...")
endif()

# troff: backslashes doubled, a line starting with . or ' protected
function(_tubedem_troff text out)
  string(REPLACE "\\" "\\\\" text "${text}")
  string(REPLACE "-" "\\-" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

execute_process(COMMAND "${PROGRAM}" --help OUTPUT_VARIABLE main RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tubedem-man.cmake: '${PROGRAM} --help' failed (${rc})")
endif()
string(REGEX MATCH "commands:\n(([ ]+[a-z]+[ ]+[^\n]*\n)+)" _block "${main}")
string(REGEX MATCHALL "\n  ([a-z]+)  " _lines "\n${CMAKE_MATCH_1}")
set(commands "")
foreach(_l IN LISTS _lines)
  string(STRIP "${_l}" _c)
  list(APPEND commands "${_c}")
endforeach()
if(NOT commands)
  message(FATAL_ERROR "tubedem-man.cmake: no commands found in '${PROGRAM} --help'")
endif()

set(page "")
foreach(cmd IN LISTS commands)
  execute_process(COMMAND "${PROGRAM}" ${cmd} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tubedem-man.cmake: '${PROGRAM} ${cmd} --help' failed (${rc})")
  endif()
  _tubedem_troff("${help}" help)
  string(TOUPPER "${cmd}" CMD)
  string(APPEND page "[COMMAND ${CMD}]\n.nf\n${help}.fi\n\n")
endforeach()
string(APPEND page
  "[EXIT STATUS]\n"
  ".TP\n0\nsuccess (for diagnose also when it names no cause or an unexplained misfit)\n"
  ".TP\n1\na failure: a file that cannot be read or written, a refused file, a failed simulation\n"
  ".TP\n2\na usage error: an unknown command or option, a missing or malformed value, an output that is one of the inputs\n\n"
  "[ENVIRONMENT]\n"
  ".TP\nTUBEDEM_JOBS\nworker processes of fit and diagnose (default: one per online CPU)\n\n"
  "[SEE ALSO]\n"
  "docs/diagnose.md and docs/python.md of the tubedem sources; the headers in tubedem/*.h.\n")
file(WRITE "${OUT}" "${page}")
