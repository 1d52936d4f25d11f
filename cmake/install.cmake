# What `cmake --install` puts where (relative to CMAKE_INSTALL_PREFIX):
#   bin/                          the five executables
#   share/armtwin/                the QoS profiles, scenarios/, configs/, config/
#   include/armtwin/{util,sim,agent/{rl,task,train,experiments}}/  the libraries' headers
#   lib/                          libarmtwin_util.a, libarmtwin_sim.a, libarmtwin_agent_{rl,task,train,experiments}.a
#   lib/cmake/armtwin/            armtwinConfig.cmake and its targets
include(CMakePackageConfigHelpers)

install(TARGETS arm_sim twin_service disturbance_service twinctl agent_service
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/services/qos/armtwin_qos.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/armtwin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios ${PROJECT_SOURCE_DIR}/configs ${PROJECT_SOURCE_DIR}/config
        DESTINATION ${CMAKE_INSTALL_DATADIR}/armtwin)

install(TARGETS armtwin_util armtwin_sim armtwin_agent_rl armtwin_agent_task armtwin_agent_train
                armtwin_agent_experiments armtwin_agent armtwin_arch EXPORT armtwinTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(dir util sim agent)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${ARMTWIN_INSTALL_INCLUDEDIR}/${dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(EXPORT armtwinTargets NAMESPACE armtwin:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armtwin)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/armtwinConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/armtwinConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armtwin)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/armtwinConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/armtwinConfig.cmake ${PROJECT_BINARY_DIR}/armtwinConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armtwin)
