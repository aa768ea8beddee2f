# What every command line of the project shares (boomsense, boomsense-client,
# boomsense-server): the checks of numeric options, how a process stops on
# SIGINT/SIGTERM. Header-only.
add_library(boomsense_cli INTERFACE)
target_include_directories(boomsense_cli INTERFACE include)
target_link_libraries(boomsense_cli INTERFACE CLI11::CLI11)
add_library(boomsense::cli ALIAS boomsense_cli)
