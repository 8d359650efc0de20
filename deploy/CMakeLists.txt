# Installation and the Debian package (docs/deploy.md): `cmake --build build --target package` gives
# build/coop_<version>_<arch>.deb. The programs go to /usr/bin, the systemd units to /usr/lib/systemd/system,
# the configuration a lab edits to /etc/coop (dpkg conffiles: an upgrade keeps local edits), the scenarios and
# the docs to /usr/share.
include(GNUInstallDirs)

set(coop_programs coop coop-sim coop-agent coop-cnmpc coop-mocap coop-actuator coop-ros2-mirror)
install(TARGETS ${coop_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# each CPU variant's solver programs (the top CMakeLists.txt), re-executed by the baseline ones on a CPU that runs them
foreach(variant ${COOP_CPU_VARIANTS})
  set(files "")
  foreach(program ${coop_variant_installed_programs})
    list(APPEND files ${CMAKE_BINARY_DIR}/libexec/coop/${variant}/${program})
  endforeach()
  install(PROGRAMS ${files} DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/coop/${variant})
endforeach()
# what the package holds, as one target (the arm64 cross-build builds it and the unit tests only)
add_custom_target(coop_programs DEPENDS ${coop_programs})

set(COOP_UNIT_DIR lib/systemd/system CACHE STRING "where the systemd units go, under the prefix")
install(FILES systemd/coop-agent@.service systemd/coop-cnmpc.service systemd/coop-sim.service systemd/coop-recorder.service
              systemd/coop-mocap.service systemd/coop-actuator@.service systemd/coop-ros2-mirror.service
              systemd/coop-mission.target
        DESTINATION ${COOP_UNIT_DIR})
install(FILES systemd/coop-.service.d/10-coop.conf DESTINATION ${COOP_UNIT_DIR}/coop-.service.d)

# /etc/coop: what a host's operator edits (absolute: the package owns them wherever the prefix is)
set(COOP_CONFIG_DIR /etc/coop CACHE PATH "the configuration directory")
set(coop_conffiles
    coop.env cyclonedds/lan-multicast.xml cyclonedds/wifi-unicast.xml cyclonedds/loopback.xml
    robots/robot-1.yaml robots/robot-2.yaml mocap.yaml scenarios/mission.yaml)
install(FILES config/coop.env DESTINATION ${COOP_CONFIG_DIR})
install(PROGRAMS security/make-pki.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/coop/security)
# another DDS beside coop on one host (Fast DDS, ROS 2's rmw_fastrtps), and the ROS 2 package of the mirror's types
install(FILES fastdds/loopback.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/coop/fastdds)
install(DIRECTORY ros2/coop_msgs DESTINATION ${CMAKE_INSTALL_DATADIR}/coop/ros2)
install(FILES cyclonedds/lan-multicast.xml cyclonedds/wifi-unicast.xml cyclonedds/loopback.xml DESTINATION ${COOP_CONFIG_DIR}/cyclonedds)
install(FILES ${PROJECT_SOURCE_DIR}/config/robots/lab-robot-1.yaml DESTINATION ${COOP_CONFIG_DIR}/robots RENAME robot-1.yaml)
install(FILES ${PROJECT_SOURCE_DIR}/config/robots/lab-robot-2.yaml DESTINATION ${COOP_CONFIG_DIR}/robots RENAME robot-2.yaml)
install(FILES ${PROJECT_SOURCE_DIR}/config/mocap-lab.yaml DESTINATION ${COOP_CONFIG_DIR} RENAME mocap.yaml)
# the lab's experiment (thesis 6.3.2) as the default mission
install(FILES ${PROJECT_SOURCE_DIR}/scenarios/thesis-6.3.2-experiment-dnmpc.yaml DESTINATION ${COOP_CONFIG_DIR}/scenarios
        RENAME mission.yaml)

file(GLOB coop_scenarios ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
install(FILES ${coop_scenarios} DESTINATION ${CMAKE_INSTALL_DATADIR}/coop/scenarios)
file(GLOB coop_docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${coop_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# --- the Debian package ---
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME coop)
set(CPACK_PACKAGE_VENDOR "coop")
set(CPACK_PACKAGE_CONTACT "coop maintainers <coop@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "cooperative transport by mobile manipulators under NMPC, over Cyclone DDS")
set(CPACK_PACKAGE_DESCRIPTION "A team of mobile manipulators carries one rigidly grasped object to a goal under centralized or\n decentralized nonlinear MPC: DDS participants run as systemd services on the robots and the host.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Depends: from the programs' shared libraries (dpkg-shlibdeps). A cross-build's sysroot has no dpkg database for
# dpkg-shlibdeps to read: it declares this list, which the native package test checks against shlibdeps' names.
set(COOP_DEB_RUNTIME_DEPENDS "coinor-libipopt1v5, libc6 (>= 2.35), libddsc0debian (>= 0.8.0), libfmt9 (>= 9.1.0+ds1), libgcc-s1 (>= 3.0), libspdlog1.10-fmt9, libstdc++6 (>= 11), libsundials-cvode6 (>= 6.4.1+dfsg1), libyaml-cpp0.7 (>= 0.7.0)")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/debian-runtime-depends "${COOP_DEB_RUNTIME_DEPENDS}\n")
if(CMAKE_CROSSCOMPILING)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  set(coop_depends "${COOP_DEB_RUNTIME_DEPENDS}, ")
else()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(coop_depends "")
endif()
# MUMPS inside Ipopt runs on any BLAS; OpenBLAS makes long horizons several times faster (docs/ocp.md)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libopenblas0-serial")
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${coop_depends}passwd")  # useradd in postinst
set(coop_control_dir ${CMAKE_CURRENT_BINARY_DIR}/debian)
file(MAKE_DIRECTORY ${coop_control_dir})
set(coop_conffile_list "")
foreach(f ${coop_conffiles})
  string(APPEND coop_conffile_list "${COOP_CONFIG_DIR}/${f}\n")
endforeach()
file(WRITE ${coop_control_dir}/conffiles "${coop_conffile_list}")
foreach(script postinst prerm postrm)
  configure_file(debian/${script} ${coop_control_dir}/${script} COPYONLY)
  file(CHMOD ${coop_control_dir}/${script} PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endforeach()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${coop_control_dir}/conffiles ${coop_control_dir}/postinst ${coop_control_dir}/prerm
    ${coop_control_dir}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
