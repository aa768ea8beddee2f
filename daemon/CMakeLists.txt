# Helpers both daemons (boomsense-server, boomsense-client) share: the clock
# interface (the real clock lives here and nowhere below), the journald-
# friendly one-line log, IPv4 parsing and sockets. Nothing in protocol/,
# can/, crane/ or estimator/ may use this folder: below the daemon edge, time
# is an argument and there are no sockets.
add_library(boomsense_daemon STATIC src/log.cpp src/clock.cpp src/net.cpp)
target_include_directories(boomsense_daemon PUBLIC include)
target_link_libraries(boomsense_daemon PUBLIC fmt::fmt PRIVATE boomsense_warnings)
add_library(boomsense::daemon ALIAS boomsense_daemon)
