# Faults survived with real processes (issue 14 item 3): SIGKILL, a full
# disk, a server clock stepped and slewed (libfaketime), a power-cycled unit,
# floods of garbage, datagrams, command and page connections. Seconds each.
find_program(BOOMSENSE_PYTHON3 python3 REQUIRED)
foreach(case sigkill disk_full clock_step power_cycle garbage datagram_flood command_flood page_flood)
  add_test(NAME faults_${case}
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/faults_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${case} $<$<BOOL:${BOOMSENSE_SANITIZE}>:--sanitized>)
  set_tests_properties(faults_${case} PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()
