boomsense_add_test(test_client
  SOURCES server_list_test.cpp sequence_tracker_test.cpp status_board_test.cpp client_loop_test.cpp robustness_test.cpp row_ingest_test.cpp
        path_delay_test.cpp
  LIBS boomsense::client boomsense::server)
