add_subdirectory(boomsense)
boomsense_add_child_directories(EXCEPT boomsense)  # added first, above
