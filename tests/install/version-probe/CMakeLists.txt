# find_package(svsdp) alone, no compiler (tests/test_install.py: which
# requests the installed version file accepts):
#   cmake -DCMAKE_PREFIX_PATH=PREFIX -DSVSDP_REQUEST=VERSION [-DCMAKE_SIZEOF_VOID_P=N] .
cmake_minimum_required(VERSION 3.14)
project(svsdp_version_probe LANGUAGES NONE)
find_package(svsdp ${SVSDP_REQUEST} CONFIG REQUIRED)
message(STATUS "svsdp_VERSION=${svsdp_VERSION}")
