# coop_dds: the C++ layer over Cyclone DDS' C API and the topics' messages (used by the nodes only).
add_library(coop_dds STATIC src/dds.cpp src/messages.cpp src/node.cpp)
target_include_directories(coop_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_dds PUBLIC coop_idl coop::core CLI11::CLI11 PRIVATE coop_warnings)
