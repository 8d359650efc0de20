# The service manager's protocol (sd_notify): each participant links it; nothing else does.
add_library(coop_service STATIC src/systemd_notify.cpp src/journal_log.cpp)
target_include_directories(coop_service PUBLIC include)
target_link_libraries(coop_service PUBLIC coop::base PRIVATE spdlog::spdlog coop_warnings)
add_library(coop::service ALIAS coop_service)
