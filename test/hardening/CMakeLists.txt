# Regression tests of issue 14 (hardening): real processes, sockets, files.
find_program(BOOMSENSE_PYTHON3 python3 REQUIRED)
foreach(case capture client_write_error outputs inputs send_time dropped numeric devices messages)
  add_test(NAME hardening_${case}
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/hardening_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${case})
  set_tests_properties(hardening_${case} PROPERTIES LABELS integration TIMEOUT 60)
endforeach()
