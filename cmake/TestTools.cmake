# The interpreter and the programs the tests call, found once at configure
# time where scripts/install-deps.sh puts them (Debian's own folders), so the
# suite never runs on whatever else happens to be first on PATH (a pyenv
# python without numpy made CI green only where numpy was installed by hand).
#
# - BOOMSENSE_PYTHON3: Debian's /usr/bin/python3 unless the cache variable names
#   another; configure fails with one line when it lacks a required module.
# - Every other tool: found in /usr/sbin, /usr/bin, /sbin, /bin first; a missing
#   one is a configure warning, and each test that needs it fails with the
#   tool's name and Debian package (boomsense_add_script_test below). Only
#   what no package can give this machine is ever a skip (SocketCAN: no vcan).
# - BOOMSENSE_TEST_TIME_SCALE: sanitizer builds run several times slower;
#   every script test's TIMEOUT and its own inner deadlines (environment
#   BOOMSENSE_TIME_SCALE) are multiplied by it.

set(_boomsense_system_dirs /usr/sbin /usr/bin /sbin /bin)

set(BOOMSENSE_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "Python 3 for the tests and benchmarks (Debian's, with python3-numpy: scripts/install-deps.sh)")
if(NOT EXISTS "${BOOMSENSE_PYTHON3}")
  message(FATAL_ERROR "boomsense: no Python 3 at ${BOOMSENSE_PYTHON3} (Debian package python3: scripts/install-deps.sh)")
endif()
# -s: no user site-packages, so what a user installed by hand is not seen.
foreach(module numpy)
  execute_process(COMMAND "${BOOMSENSE_PYTHON3}" -s -c "import ${module}" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "boomsense: ${BOOMSENSE_PYTHON3} lacks the module ${module} "
                        "(Debian package python3-${module}: scripts/install-deps.sh)")
  endif()
endforeach()

# name -> "program-or-file|Debian package"; a name with a slash is a file.
set(_boomsense_tools
    "mosquitto|mosquitto|mosquitto"
    "mosquitto_sub|mosquitto_sub|mosquitto-clients"
    "mosquitto_pub|mosquitto_pub|mosquitto-clients"
    "mosquitto_passwd|mosquitto_passwd|mosquitto"
    "openssl|openssl|openssl"
    "chromium|chromium|chromium"
    "zstd|zstd|zstd"
    "systemd_analyze|systemd-analyze|systemd"
    "qemu_system_arm|qemu-system-arm|qemu-system-arm"
    "arm_none_eabi_gxx|arm-none-eabi-g++|gcc-arm-none-eabi"
    "arm_none_eabi_size|arm-none-eabi-size|binutils-arm-none-eabi"
    "libfaketime|/usr/lib/x86_64-linux-gnu/faketime/libfaketime.so.1|libfaketime")
set(BOOMSENSE_TEST_TOOL_NAMES "")
foreach(entry IN LISTS _boomsense_tools)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 name)
  list(GET fields 1 program)
  list(GET fields 2 package)
  string(TOUPPER "${name}" upper)
  set(var BOOMSENSE_TOOL_${upper})
  if(program MATCHES "/")
    if(NOT DEFINED CACHE{${var}} OR NOT EXISTS "${${var}}")
      if(EXISTS "${program}")
        set(${var} "${program}" CACHE FILEPATH "${package}" FORCE)
      else()
        set(${var} "${var}-NOTFOUND" CACHE FILEPATH "${package}" FORCE)
      endif()
    endif()
  else()
    # Debian's folders first; PATH only when the tool is not there at all.
    find_program(${var} NAMES ${program} PATHS ${_boomsense_system_dirs} NO_DEFAULT_PATH)
    find_program(${var} NAMES ${program})
  endif()
  set(BOOMSENSE_TOOL_PACKAGE_${upper} "${package}")
  set(BOOMSENSE_TOOL_PROGRAM_${upper} "${program}")
  if(NOT ${var})
    message(WARNING "boomsense: ${program} not found: the tests that need it will fail "
                    "(Debian package ${package}: scripts/install-deps.sh)")
  endif()
  list(APPEND BOOMSENSE_TEST_TOOL_NAMES ${name})
endforeach()

if(NOT DEFINED BOOMSENSE_TEST_TIME_SCALE)
  if(BOOMSENSE_SANITIZE OR BOOMSENSE_TSAN)
    set(_scale 4)
  else()
    set(_scale 1)
  endif()
  set(BOOMSENSE_TEST_TIME_SCALE ${_scale} CACHE STRING
      "Factor on every script test's timeout and inner deadlines (4 under the sanitizers)")
endif()

# The environment every script test runs in: the tools by path, the time
# scale, no user site-packages, no .pyc written into the source tree.
set(BOOMSENSE_TEST_ENVIRONMENT
    "BOOMSENSE_TIME_SCALE=${BOOMSENSE_TEST_TIME_SCALE}" "PYTHONNOUSERSITE=1" "PYTHONDONTWRITEBYTECODE=1"
    "BOOMSENSE_PYTHON3=${BOOMSENSE_PYTHON3}")
foreach(name IN LISTS BOOMSENSE_TEST_TOOL_NAMES)
  string(TOUPPER "${name}" upper)
  if(BOOMSENSE_TOOL_${upper})
    list(APPEND BOOMSENSE_TEST_ENVIRONMENT "BOOMSENSE_TOOL_${upper}=${BOOMSENSE_TOOL_${upper}}")
  endif()
endforeach()

# boomsense_add_script_test(NAME n COMMAND ... [TIMEOUT s] [TOOLS t ...]
#                           [PROPERTIES k v ...])
# A process-level test. TIMEOUT (seconds on an optimised build) is scaled by
# BOOMSENSE_TEST_TIME_SCALE. When a tool of TOOLS was not found the test is
# still added, and fails naming the tool and its package.
function(boomsense_add_script_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "COMMAND;TOOLS;PROPERTIES" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 60)
  endif()
  set(missing "")
  foreach(tool IN LISTS ARG_TOOLS)
    string(TOUPPER "${tool}" upper)
    if(NOT DEFINED BOOMSENSE_TOOL_PACKAGE_${upper})
      message(FATAL_ERROR "boomsense_add_script_test(${ARG_NAME}): unknown tool ${tool} (cmake/TestTools.cmake)")
    endif()
    if(NOT BOOMSENSE_TOOL_${upper})
      list(APPEND missing "${BOOMSENSE_TOOL_PROGRAM_${upper}} (Debian package ${BOOMSENSE_TOOL_PACKAGE_${upper}})")
    endif()
  endforeach()
  if(missing)
    string(REPLACE ";" ", " what "${missing}")
    add_test(NAME ${ARG_NAME} COMMAND ${CMAKE_COMMAND} -E echo
             "${ARG_NAME}: FAIL: needs ${what}, not found at configure time: run scripts/install-deps.sh and configure again")
    set_tests_properties(${ARG_NAME} PROPERTIES FAIL_REGULAR_EXPRESSION "FAIL: needs")
  else()
    add_test(NAME ${ARG_NAME} COMMAND ${ARG_COMMAND})
  endif()
  math(EXPR timeout "${ARG_TIMEOUT} * ${BOOMSENSE_TEST_TIME_SCALE}")
  # COST: with no timings of an earlier run (a fresh build folder) ctest
  # starts tests in descending COST, so the process-level tests, those allowed
  # longest first, start before the short unit tests that then fill the gaps:
  # no long test left to run alone at the end.
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS integration TIMEOUT ${timeout} COST ${ARG_TIMEOUT}
                       ENVIRONMENT "${BOOMSENSE_TEST_ENVIRONMENT}" ${ARG_PROPERTIES})
endfunction()
