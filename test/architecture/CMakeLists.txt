# The rooms of docs/architecture.md on the sources' #include lines (issue 25).
boomsense_add_script_test(NAME architecture_include_rules TIMEOUT 30
  COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/include_rules.py ${PROJECT_SOURCE_DIR})
