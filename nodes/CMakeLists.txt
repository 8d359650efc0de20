add_subdirectory(dds)

# The executables: thin shells around core/ (and, later, sim/ and drivers/).
add_executable(coop coop/main.cpp coop/dds_run.cpp)
target_link_libraries(coop PRIVATE coop::core coop::sim coop_dds CLI11::CLI11 coop_warnings)
add_dependencies(coop coop-sim coop-agent coop-cnmpc)
set_target_properties(coop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The DDS participants, each its own process.
foreach(node sim agent cnmpc)
  add_executable(coop-${node} ${node}/main.cpp)
  target_link_libraries(coop-${node} PRIVATE coop_dds coop::sim coop_warnings)
  set_target_properties(coop-${node} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
