# drivers/: the hardware's wire protocols, without control logic and without DDS (docs/architecture.md).
#   coop::drivers            Dynamixel Protocol 1.0 (through the ArbotiX-M) and the arm driver, the base
#                            board's framed protocol, mecanum kinematics, the QTM real-time protocol, a serial
#                            port. Depends on coop::base only (no Eigen, no solver, no DDS).
#   coop::robot_config       a robot's and the motion capture's configuration files.
#   coop::simulated_devices  the simulated ArbotiX + servo chain, base board and QTM server, the pty that carries
#                            a simulated device's bytes, and a simulated robot made of them (tests, simulated
#                            runs): not linked by what runs on a robot.
add_library(coop_drivers STATIC src/dynamixel.cpp src/base_board.cpp src/mecanum.cpp src/qtm.cpp src/serial_port.cpp src/tcp.cpp
            src/arm.cpp src/base.cpp src/qtm_client.cpp)
add_library(coop::drivers ALIAS coop_drivers)
target_include_directories(coop_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_drivers PUBLIC coop::base PRIVATE coop_warnings)



# coop::robot_config: a robot's configuration file (the actuator participant and the simulated devices read it)
add_library(coop_robot_config STATIC src/robot_config.cpp)
add_library(coop::robot_config ALIAS coop_robot_config)
target_link_libraries(coop_robot_config PUBLIC coop::drivers coop::policy PRIVATE coop::config coop_warnings)

add_library(coop_simulated_devices STATIC src/sim_arbotix.cpp src/sim_base_board.cpp src/sim_qtm_server.cpp src/simulated_serial_device.cpp
            src/simulated_robot.cpp)
add_library(coop::simulated_devices ALIAS coop_simulated_devices)
find_package(Threads REQUIRED)
target_link_libraries(coop_simulated_devices PUBLIC coop::drivers coop::robot_config Threads::Threads PRIVATE coop_warnings)
