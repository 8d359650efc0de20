# Interop with a DDS nobody here wrote: Debian's eProsima Fast DDS 2.9 and fastddsgen (deploy/setup.sh installs
# them), docs/interop.md. Built where both are found; the tests (interop_test.sh) run as root in network
# namespaces of their own and skip (77) elsewhere.
find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
find_program(COOP_FASTDDSGEN fastddsgen)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND OR NOT COOP_FASTDDSGEN)
  message(STATUS "coop: Fast DDS interop tests off (libfastrtps-dev and fastddsgen not found; deploy/setup.sh installs them)")
  return()
endif()

# The types as fastddsgen makes them from the same IDL (plain CDR, which Cyclone's @final types are on the wire)
set(gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
set(idl ${PROJECT_SOURCE_DIR}/idl/coop.idl)
add_custom_command(OUTPUT ${gen}/coop.cxx ${gen}/coop.h ${gen}/coopPubSubTypes.cxx ${gen}/coopPubSubTypes.h
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
                   COMMAND ${COOP_FASTDDSGEN} -replace -d ${gen} ${idl}
                   DEPENDS ${idl} COMMENT "fastddsgen idl/coop.idl" VERBATIM)
# and the ROS 2 mirror's as a ROS 2 machine has them: the .msg files in IDL (as rosidl writes them), then
# fastddsgen -typeros2 (the type names coop_msgs::msg::dds_::<Name>_)
set(msgs ${PROJECT_SOURCE_DIR}/deploy/ros2/coop_msgs/msg)
file(GLOB msg_files ${msgs}/*.msg)
add_custom_command(OUTPUT ${gen}/coop_msgs.cxx ${gen}/coop_msgs.h ${gen}/coop_msgsPubSubTypes.cxx ${gen}/coop_msgsPubSubTypes.h
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
                   COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/msg_types.py ros-idl ${msgs} ${gen}/coop_msgs.idl
                   COMMAND ${COOP_FASTDDSGEN} -typeros2 -replace -d ${gen} ${gen}/coop_msgs.idl
                   DEPENDS ${msg_files} msg_types.py COMMENT "fastddsgen -typeros2 deploy/ros2/coop_msgs" VERBATIM)
add_executable(coop_fastdds_peer fastdds_peer.cpp ${gen}/coop.cxx ${gen}/coopPubSubTypes.cxx ${gen}/coop_msgs.cxx
               ${gen}/coop_msgsPubSubTypes.cxx)
target_include_directories(coop_fastdds_peer PRIVATE ${gen})
target_link_libraries(coop_fastdds_peer PRIVATE fastrtps fastcdr nlohmann_json::nlohmann_json)
# the generated code is eProsima's, not held to our warnings
set_source_files_properties(${gen}/coop.cxx ${gen}/coopPubSubTypes.cxx ${gen}/coop_msgs.cxx ${gen}/coop_msgsPubSubTypes.cxx
                            PROPERTIES COMPILE_OPTIONS -w)
set_target_properties(coop_fastdds_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

foreach(case echo commands estop leak ros2)
  if(case STREQUAL "echo")
    set(name Interop.FastDdsReadsEveryTopicOfARunWithTheFieldValuesCoopSent)
  elseif(case STREQUAL "commands")
    set(name Interop.AFastDdsCommandIsTakenLikeCoopsOwnAndAMalformedOneIsDropped)
  elseif(case STREQUAL "estop")
    set(name Interop.AnOperatorsFastDdsEStopStopsTheTeamWithinThreePeriods)
  elseif(case STREQUAL "ros2")
    set(name Interop.RosTwoReadsTheMirrorTopicsWithTheValuesCoopSent)
  else()
    set(name Interop.PinnedToLoopbackNoRtpsFrameReachesAnotherInterface)
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.sh ${CMAKE_BINARY_DIR} ${case})
  set_tests_properties(${name} PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
