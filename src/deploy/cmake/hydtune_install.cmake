# Install and package (docs/deploy-c-python.md): `cmake --install build --prefix P` puts
#   P/bin/hydtune, hydtune-identify, hydtune-optimize (hydtune runs them from its own directory)
#   and hydtune_deploy_demo;
#   P/include/hydtune/hydtune_runtime.h; P/lib/libhydtune_runtime.so and .a;
#   P/lib/cmake/hydtune/hydtuneConfig.cmake (+ version) with hydtune::runtime(_static) and
#   hydtune::deploy (the C++ runtime: P/lib/libhydtune_deploy_cxx.a, P/include/hydtune/cxx);
#   P/lib/pkgconfig/hydtune-runtime.pc; the Python package (src/python/CMakeLists.txt).
# CPack (`cpack --config build/CPackConfig.cmake -G DEB`) makes a .deb of the same.
# cpack installs without building `all` first (the unit tests): the installed targets are
# built by the default build anyway.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# lib/, not lib/x86_64-linux-gnu: the layout the C ABI's documentation names.
set(CMAKE_INSTALL_LIBDIR lib)

install(TARGETS hydtune hydtune-identify hydtune-optimize hydtune_deploy_demo
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
set_target_properties(hydtune_runtime_shared PROPERTIES EXPORT_NAME runtime)
set_target_properties(hydtune_runtime_static PROPERTIES EXPORT_NAME runtime_static)
install(TARGETS hydtune_runtime_shared hydtune_runtime_static EXPORT hydtuneTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_SOURCE_DIR}/src/deploy/hydtune_runtime.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydtune COMPONENT runtime)
# The C++ runtime (hydtune::deploy): the archive and the headers deploy/runtime.h includes, in
# the tree's layout under include/hydtune/cxx ("deploy/runtime.h", "hydtune/plant.h").
install(TARGETS hydtune_deploy_cxx EXPORT hydtuneTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime)
foreach(h deploy/runtime.h core/controller.h core/signals.h core/errors.h)
  get_filename_component(d ${h} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/src/${h}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydtune/cxx/${d} COMPONENT runtime)
endforeach()
foreach(h dimension.h plant.h plant_fields.h scalar.h)
  install(FILES ${PROJECT_SOURCE_DIR}/models/hydtune/${h}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydtune/cxx/hydtune COMPONENT runtime)
endforeach()
set(HYDTUNE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hydtune)
install(EXPORT hydtuneTargets NAMESPACE hydtune:: DESTINATION ${HYDTUNE_CMAKE_DIR}
        COMPONENT runtime)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/hydtuneConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/hydtuneConfig.cmake
                              INSTALL_DESTINATION ${HYDTUNE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hydtuneConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hydtuneConfig.cmake
              ${PROJECT_BINARY_DIR}/hydtuneConfigVersion.cmake
        DESTINATION ${HYDTUNE_CMAKE_DIR} COMPONENT runtime)
# The .pc file's prefix is the install prefix, resolved at install time (--prefix P).
install(CODE "
  set(CMAKE_INSTALL_LIBDIR ${CMAKE_INSTALL_LIBDIR})
  set(CMAKE_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(PROJECT_VERSION ${PROJECT_VERSION})
  configure_file(${CMAKE_CURRENT_LIST_DIR}/hydtune-runtime.pc.in
                 \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig/hydtune-runtime.pc\"
                 @ONLY)
  message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig/hydtune-runtime.pc\")
" COMPONENT runtime)

set(CPACK_PACKAGE_NAME hydtune)
set(CPACK_PACKAGE_VENDOR "hydtune")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Model-based design and tuning of electro-hydraulic servo systems, and its deploy runtime")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "hydtune developers <hydtune@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared-library dependencies (NLopt, Ceres' linear algebra, the C++ library) from the
# binaries, by dpkg-shlibdeps.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
include(CPack)
