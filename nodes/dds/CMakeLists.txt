# coop_dds: the C++ layer over Cyclone DDS' C API, the topics' messages and what every participant shares
# (used by the nodes only). No solver: a participant that does not plan links no Ipopt.
add_library(coop_dds STATIC src/dds.cpp src/messages.cpp src/node.cpp src/observer.cpp)
target_include_directories(coop_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_dds PUBLIC coop_idl coop::scenario coop::policy coop::service CLI11::CLI11 spdlog::spdlog PRIVATE coop_warnings)
