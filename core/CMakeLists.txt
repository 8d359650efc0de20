# coop::core - the model, geometry, scenario files (and later the OCP and controllers). No DDS here.
add_library(coop_core STATIC
  src/agent.cpp
  src/geometry.cpp
  src/model_terms.cpp
  src/scenario.cpp
  src/terms.cpp
)
add_library(coop::core ALIAS coop_core)
target_include_directories(coop_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_core PUBLIC Eigen3::Eigen spdlog::spdlog PRIVATE yaml-cpp coop_warnings)
