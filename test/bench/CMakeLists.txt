# The bench helper scripts (bench/heldout, bench/crane_dev): what they report from a
# crane folder they are given, and what they refuse. Pure Python, seconds.
boomsense_add_script_test(NAME bench_session_facts TIMEOUT 60
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/session_facts_test.py
          ${PROJECT_SOURCE_DIR}/bench/heldout/session_facts.py)
boomsense_add_script_test(NAME bench_session_bias TIMEOUT 60
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/session_bias_test.py
          ${PROJECT_SOURCE_DIR}/bench/crane_dev/session_bias.py)
boomsense_add_script_test(NAME bench_rezero TIMEOUT 60
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/rezero_test.py
          ${PROJECT_SOURCE_DIR}/bench/heldout/rezero.py)
