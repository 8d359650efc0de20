# The executables: thin shells around core/ (and, later, sim/ and drivers/).
add_executable(coop coop/main.cpp)
target_link_libraries(coop PRIVATE coop::core coop::sim CLI11::CLI11 coop_warnings)
set_target_properties(coop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
