# One folder per estimator concern (calibration, attitude, timing, pose,
# impacts, pipeline); each has its own CMakeLists.txt. I/O-free where possible:
# the estimator never knows about sockets, CAN or clocks.
foreach(part calibration attitude timing pose impacts pipeline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
