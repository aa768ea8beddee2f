# Benchmarks: built with the project, run by hand (commands in docs/performance.md).
boomsense_add_child_directories()
