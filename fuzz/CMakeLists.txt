# libFuzzer targets for what reads bytes from outside: the service port's
# frame decoder and message parser, the parameter-set container and the
# event-log checker. Built on its own with clang (tools/test, suite fuzz):
#   cmake -S fuzz -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
cmake_minimum_required(VERSION 3.25)
project(stereoweigh_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: -DCMAKE_CXX_COMPILER=clang++-14")
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(ZLIB REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_library(sw_warnings INTERFACE)
add_library(sw_cold INTERFACE)  # (its -O1 is set for every file below)
# Everything instrumented for coverage and checked by ASan (leaks included) and UBSan.
add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                    -fno-sanitize-recover=all)
add_link_options(-fsanitize=address,undefined)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../firmware/service service)
add_executable(fuzz_service fuzz_service.cpp)
target_link_options(fuzz_service PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_service PRIVATE sw_service)
# The service server's request handling, with stand-in handlers: the server
# and the serial port it is built with, nothing of the appliance.
find_package(spdlog REQUIRED)
add_executable(fuzz_server fuzz_server.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/app/src/service_port/service_server.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/hal/src/serial_port.cpp)
target_include_directories(fuzz_server PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/app/src
                           ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/hal/include)
target_link_options(fuzz_server PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_server PRIVATE sw_service spdlog::spdlog)
