# The CMake package files of the installed library, written by CMake's own
# helpers (CMakePackageConfigHelpers) in script mode, since the library is
# built by the Makefile, not by CMake (`make install` runs this):
#   cmake -DSVSDP_VERSION=X.Y.Z -DSVSDP_POINTER_SIZE=8 -DOUT=DIR -P svsdp-package.cmake
# writes DIR/svsdpConfig.cmake (from svsdpConfig.cmake.in, relocatable: the
# prefix is computed from the file's own location, lib/cmake/svsdp) and
# DIR/svsdpConfigVersion.cmake.
cmake_minimum_required(VERSION 3.14)
include(CMakePackageConfigHelpers)

foreach(var SVSDP_VERSION SVSDP_POINTER_SIZE OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "svsdp-package.cmake: -D${var}=... is required")
  endif()
endforeach()

# svsdp/version.h: while MAJOR is 0 a MINOR step may break the API.
if(SVSDP_VERSION VERSION_LESS 1)
  set(compatibility SameMinorVersion)
else()
  set(compatibility SameMajorVersion)
endif()

# The archives are built for one pointer size: the version file refuses a
# project of another (it reads CMAKE_SIZEOF_VOID_P, unset in script mode).
set(CMAKE_SIZEOF_VOID_P ${SVSDP_POINTER_SIZE})
write_basic_package_version_file(${OUT}/svsdpConfigVersion.cmake
  VERSION ${SVSDP_VERSION} COMPATIBILITY ${compatibility})

# INSTALL_PREFIX only sets where lib/cmake/svsdp is relative to: the file
# holds no absolute path.
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/svsdpConfig.cmake.in ${OUT}/svsdpConfig.cmake
  INSTALL_DESTINATION lib/cmake/svsdp INSTALL_PREFIX /prefix NO_SET_AND_CHECK_MACRO)
