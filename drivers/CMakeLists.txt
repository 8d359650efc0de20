# drivers/: the hardware's wire protocols, without control logic and without DDS (docs/architecture.md).
#   coop::drivers  Dynamixel Protocol 1.0 (through the ArbotiX-M), the base board's framed protocol, mecanum
#                  kinematics. Depends on coop::base only (no Eigen, no solver, no DDS).
add_library(coop_drivers STATIC src/dynamixel.cpp src/base_board.cpp src/mecanum.cpp src/qtm.cpp src/serial_port.cpp)
add_library(coop::drivers ALIAS coop_drivers)
target_include_directories(coop_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_drivers PUBLIC coop::base PRIVATE coop_warnings)
