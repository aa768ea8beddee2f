boomsense_add_test(test_live SOURCES live_test.cpp LIBS boomsense::live boomsense::can nlohmann_json::nlohmann_json)
target_compile_definitions(test_live PRIVATE BOOMSENSE_CRANE_TOML="${PROJECT_SOURCE_DIR}/config/crane.toml"
                                             BOOMSENSE_LIVE_CALIB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/calib")

# The page in headless Chromium, fed by the live simulator through six
# servers (fails naming chromium when it is missing). The calibration is
# data/calib/pose.json, fitted on the simulator's seed-1 drive (docs/live.md).
boomsense_add_script_test(NAME integration_live_page TIMEOUT 120 TOOLS chromium
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/live_page_test.py
          $<TARGET_FILE_DIR:boomsense-client> ${CMAKE_CURRENT_SOURCE_DIR}/data/calib
          ${PROJECT_SOURCE_DIR}/config/crane.toml
          $<$<OR:$<BOOL:${BOOMSENSE_SANITIZE}>,$<BOOL:${BOOMSENSE_TSAN}>>:--sanitized>
          --sim $<IF:$<BOOL:${BOOMSENSE_SIM_EXECUTABLE}>,${BOOMSENSE_SIM_EXECUTABLE},$<TARGET_FILE:boomsense>>
  PROPERTIES RUN_SERIAL TRUE)

# MQTT telemetry against a real mosquitto broker, and the pose on CAN as a
# candump stream decoded by the project's reader (issue 15; fails naming
# mosquitto when it is missing). data/impacts.json: `boomsense calib
# impacts` on the simulator's seed-1 strike session (docs/mqtt.md).
add_executable(can_out_check can_out_check.cpp)
target_link_libraries(can_out_check PRIVATE boomsense::can boomsense_warnings)
boomsense_add_script_test(NAME integration_egress TIMEOUT 180 TOOLS mosquitto mosquitto_sub
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/egress_test.py
          $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/config/crane.toml
          ${CMAKE_CURRENT_SOURCE_DIR}/data/calib ${CMAKE_CURRENT_SOURCE_DIR}/data/impacts.json
          $<TARGET_FILE:can_out_check> $<$<BOOL:${BOOMSENSE_SANITIZE}>:--sanitized>
  PROPERTIES RUN_SERIAL TRUE)
boomsense_add_test(test_egress SOURCES egress_unit_test.cpp standard_can_test.cpp sparkplug_unit_test.cpp LIBS boomsense::egress boomsense::can)
target_link_libraries(test_egress PRIVATE nlohmann_json::nlohmann_json)
# TLS, password and option errors against a real mosquitto (no simulator).
boomsense_add_script_test(NAME integration_mqtt_tls TIMEOUT 120 TOOLS mosquitto mosquitto_sub mosquitto_passwd openssl
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_tls_test.py
          $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/config/crane.toml ${CMAKE_CURRENT_SOURCE_DIR}/data/calib)
# Issue 27: Sparkplug B against a real mosquitto with a host written from the
# specification, and the standard J1939 slope-sensor messages decoded from the
# SPN definitions (both in test/live/standard_outputs_test.py).
boomsense_add_script_test(NAME integration_standard_outputs TIMEOUT 240 TOOLS mosquitto mosquitto_sub mosquitto_pub
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/standard_outputs_test.py
          $<TARGET_FILE_DIR:boomsense-client> ${PROJECT_SOURCE_DIR}/config/crane.toml
          ${CMAKE_CURRENT_SOURCE_DIR}/data/calib ${CMAKE_CURRENT_SOURCE_DIR}/data/impacts.json
          $<$<BOOL:${BOOMSENSE_SANITIZE}>:--sanitized>
  PROPERTIES RUN_SERIAL TRUE)
