# The crane-dev guard (issue 12): the optimised build only (the sanitizer
# build's figures are the same, and its commands take minutes).
if(NOT BOOMSENSE_SANITIZE)
  find_program(BOOMSENSE_PYTHON3 python3 REQUIRED)
  set(BOOMSENSE_CRANE_DEV_DIR "${CMAKE_SOURCE_DIR}/../shared/crane-dev" CACHE PATH "crane-dev (packed), for the CI guard")
  add_test(NAME crane_dev_guard
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/guard.py $<TARGET_FILE:boomsense>
            ${CMAKE_SOURCE_DIR}/bench/crane_dev/floor.txt ${BOOMSENSE_CRANE_DEV_DIR} ${CMAKE_BINARY_DIR}/crane-dev-guard)
  set_tests_properties(crane_dev_guard PROPERTIES LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
