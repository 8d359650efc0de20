# The service manager's protocol (sd_notify): each participant links it; nothing else does.
add_library(coop_service STATIC src/systemd_notify.cpp src/journal_log.cpp)
target_include_directories(coop_service PUBLIC include)
target_link_libraries(coop_service PUBLIC coop::base PRIVATE spdlog::spdlog coop_warnings)
add_library(coop::service ALIAS coop_service)

# Which build of a program runs on this CPU (coop/service/cpu_variant.hpp): the solver programs link it. A
# variant's build knows itself by COOP_CPU_VARIANT and re-executes nothing.
add_library(coop_cpu_variant STATIC src/cpu_variant.cpp)
target_include_directories(coop_cpu_variant PUBLIC include)
target_link_libraries(coop_cpu_variant PUBLIC coop::base PRIVATE coop_warnings)
list(JOIN COOP_CPU_VARIANTS " " coop_built_variants)
target_compile_definitions(coop_cpu_variant PRIVATE COOP_BUILT_CPU_VARIANTS="${coop_built_variants}"
                           $<$<BOOL:${COOP_CPU_VARIANT}>:COOP_CPU_VARIANT="${COOP_CPU_VARIANT}">)
add_library(coop::cpu_variant ALIAS coop_cpu_variant)
