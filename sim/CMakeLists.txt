# sim/: depends on core/ only.
#   coop::plant   the kinematic and dynamic plants (CVODE between samples), the delay line    scenario, SUNDIALS
#   coop::inproc  the closed loop in one process                                          plant, control, run
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
add_library(coop_plant STATIC src/cvode.cpp src/kinematic_plant.cpp src/dynamic_plant.cpp src/dynamic_team.cpp)
add_library(coop::plant ALIAS coop_plant)
target_include_directories(coop_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_plant PUBLIC coop::scenario PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense coop_warnings)

add_library(coop_inproc STATIC src/inproc_run.cpp)
add_library(coop::inproc ALIAS coop_inproc)
target_link_libraries(coop_inproc PUBLIC coop_plant coop::control coop::run PRIVATE coop_warnings)
