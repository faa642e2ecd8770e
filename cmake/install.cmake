# Install rules and the package configuration: find_package(keel) in another CMake project gives
# keel::base, keel::synthesis, keel::models, keel::solvers, keel::problems, keel::studies,
# keel::benchmarks (and keel::keel, the command). The libraries are static; keelConfig.cmake
# finds the same third-party packages the build used (Debian packages, scripts/install-deps.sh).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(keel_installed_libraries keel_base keel_synthesis keel_models keel_solvers keel_problems
                             keel_studies keel_benchmarks keel_benchmarks_mpi)
foreach(target ${keel_installed_libraries})
  string(REPLACE "keel_" "" export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
endforeach()
# keel_warnings carries only keel's own warning flags; it is exported because the static
# libraries name it (for linking, where it adds nothing).
set_target_properties(keel_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS ${keel_installed_libraries} keel_warnings EXPORT keelTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS keel EXPORT keelTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(folder base synthesis models solvers problems studies benchmarks)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${folder}/ DESTINATION include/keel/${folder}
          FILES_MATCHING PATTERN "*.hpp" PATTERN "micro" EXCLUDE)
endforeach()

set(keel_config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/keel)
install(EXPORT keelTargets NAMESPACE keel:: DESTINATION ${keel_config_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/keelConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/keelConfig.cmake
                              INSTALL_DESTINATION ${keel_config_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/keelConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/keelConfig.cmake ${PROJECT_BINARY_DIR}/keelConfigVersion.cmake
        DESTINATION ${keel_config_dir})
install(FILES ${PROJECT_SOURCE_DIR}/cmake/blas.cmake DESTINATION ${keel_config_dir}
        RENAME keelBlas.cmake)
