# boomsense_add_child_directories([EXCEPT NAME...]): add_subdirectory() for
# every folder below the current one that has a CMakeLists.txt, so that a new
# test, benchmark or tool folder needs no line anywhere else.
function(boomsense_add_child_directories)
  cmake_parse_arguments(ARG "" "" "EXCEPT" ${ARGN})
  file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
  foreach(child IN LISTS children)
    get_filename_component(name ${child} NAME)
    if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt AND NOT name IN_LIST ARG_EXCEPT)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()
