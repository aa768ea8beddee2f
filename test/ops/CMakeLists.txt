# Operations (issue 15, items 3 and 4): metrics scraped from real daemons
# (the server's `metrics` command, the client's GET /metrics) and parsed
# strictly; the systemd units checked by systemd-analyze; the daemons' sd_notify
# messages on the test's own socket. Real processes, ptys, loopback sockets.
find_program(BOOMSENSE_PYTHON3 python3 REQUIRED)
foreach(case parser server client)
  add_test(NAME ops_metrics_${case}
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/config/crane.toml
            ${PROJECT_SOURCE_DIR}/test/live/data/calib ${case})
  set_tests_properties(ops_metrics_${case} PROPERTIES LABELS integration TIMEOUT 90)
endforeach()
foreach(case units notify_server notify_client)
  add_test(NAME ops_systemd_${case}
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/systemd_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/deploy ${case})
  set_tests_properties(ops_systemd_${case} PROPERTIES LABELS integration TIMEOUT 60 SKIP_RETURN_CODE 77)
endforeach()

boomsense_add_test(test_ops SOURCES ops_unit_test.cpp LIBS boomsense::client boomsense::live boomsense::daemon)
