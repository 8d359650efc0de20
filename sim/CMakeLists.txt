# coop::sim - the plant and the in-process closed loop. Depends on core/ only.
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvode nvecserial)
add_library(coop_sim STATIC
  src/cvode.cpp
  src/inproc_run.cpp
  src/kinematic_plant.cpp
)
add_library(coop::sim ALIAS coop_sim)
target_include_directories(coop_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_sim PUBLIC coop::core PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial coop_warnings)
