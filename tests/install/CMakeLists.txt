# An embedding project (tests/test_install.py): the C and the C++ consumer
# against each of the installed library's targets, found with
#   cmake -DCMAKE_PREFIX_PATH=PREFIX [-DSVSDP_REQUEST=VERSION] .
cmake_minimum_required(VERSION 3.14)
project(svsdp_consumer LANGUAGES C CXX)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(svsdp ${SVSDP_REQUEST} CONFIG REQUIRED)
message(STATUS "svsdp_VERSION=${svsdp_VERSION}")

foreach(real double float)
  add_executable(consumer_c_${real} consumer.c)
  add_executable(consumer_cpp_${real} consumer.cpp)
  foreach(exe consumer_c_${real} consumer_cpp_${real})
    target_compile_options(${exe} PRIVATE -Wall -Wextra -Werror -pedantic)
    target_link_libraries(${exe} PRIVATE svsdp::${real})
  endforeach()
endforeach()
