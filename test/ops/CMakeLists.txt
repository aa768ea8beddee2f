# Operations (issue 15, items 3 and 4): metrics scraped from real daemons
# (the server's `metrics` command, the client's GET /metrics) and parsed
# strictly; the systemd units checked by systemd-analyze; the daemons' sd_notify
# messages on the test's own socket. Real processes, ptys, loopback sockets.
foreach(case parser server client)
  boomsense_add_script_test(NAME ops_metrics_${case} TIMEOUT 90
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/config/crane.toml
            ${PROJECT_SOURCE_DIR}/test/live/data/calib ${case})
endforeach()
foreach(case units notify_server notify_client)
  boomsense_add_script_test(NAME ops_systemd_${case} TIMEOUT 60 TOOLS systemd_analyze
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/systemd_test.py
            $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/deploy ${case})
endforeach()

boomsense_add_test(test_ops SOURCES ops_unit_test.cpp LIBS boomsense::client boomsense::egress boomsense::live_model boomsense::daemon)
