cmake_minimum_required(VERSION 3.22)
project(rhid VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the 1 kHz loop and the benchmarks are meant to be built optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RHID_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(RHID_BUILD_TESTS "Build the test suite" ON)
option(RHID_BUILD_BENCH "Build the benchmarks" ON)

# Instruction set. AUTO (default): x86-64-v3 (AVX2, FMA, BMI2; x86 CPUs since 2013-2015) when
# the compiler takes -march=x86-64-v3 and the build machine runs it, else the distribution's
# baseline. Binaries built with it do not run on a CPU without AVX2/FMA: set OFF to build for one.
# Every unit gets EIGEN_MAX_ALIGN_BYTES=16 with it, the alignment Debian's Eigen-using libraries
# (KDL) were built with; without that, objects passed across the two crash (AVX aligns to 32).
# No native-architecture build (every extension of this CPU): it adds AVX-512, which measured
# slower here.
set(RHID_X86_64_V3 AUTO CACHE STRING "Build for x86-64-v3 (AVX2/FMA): AUTO, ON or OFF")
set_property(CACHE RHID_X86_64_V3 PROPERTY STRINGS AUTO ON OFF)
set(rhid_v3 OFF)
if(RHID_X86_64_V3 STREQUAL "ON")
  set(rhid_v3 ON)
elseif(RHID_X86_64_V3 STREQUAL "AUTO" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs("
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") &&
             __builtin_cpu_supports(\"bmi2\") ? 0 : 1;
    }" RHID_HOST_RUNS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  set(rhid_v3 ${RHID_HOST_RUNS_X86_64_V3})
elseif(NOT RHID_X86_64_V3 MATCHES "^(AUTO|OFF)$")
  message(FATAL_ERROR "RHID_X86_64_V3: expected AUTO, ON or OFF, got '${RHID_X86_64_V3}'")
endif()
if(rhid_v3)
  add_compile_options(-march=x86-64-v3)
  add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16)
  # g++ 12 then reports Eigen's AVX loads over a 3-vector (a 4-wide packet of which the code uses
  # 3 lanes, Eigen's own partial-packet handling) as -Warray-bounds; seen in world.cpp and
  # hqp_controller.cpp, none in project code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-array-bounds>)
  endif()
  message(STATUS "RHID: building for x86-64-v3 (AVX2/FMA), EIGEN_MAX_ALIGN_BYTES=16")
else()
  message(STATUS "RHID: building for the baseline instruction set (RHID_X86_64_V3=${RHID_X86_64_V3})")
endif()

set(RHID_WARNINGS -Wall -Wextra)
if(RHID_WERROR)
  list(APPEND RHID_WARNINGS -Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 QUIET)
if(NOT CLI11_FOUND)
  # libcli11-dev ships the header only; make an interface target for it.
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  set_target_properties(CLI11::CLI11 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${CLI11_INCLUDE_DIR})
endif()

# Every project target gets the same warnings.
function(rhid_target_defaults target)
  target_compile_options(${target} PRIVATE ${RHID_WARNINGS})
endfunction()

# Absolute path of the source tree, for tests and tools that read configs/.
set(RHID_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(robot_agent)
add_subdirectory(sim_world)
add_subdirectory(idl)
add_subdirectory(mission_fsm)
add_subdirectory(hub)
add_subdirectory(tools)

if(RHID_BUILD_TESTS OR RHID_BUILD_BENCH)
  # Independent reference dynamics (KDL), for the verification tests and the benchmarks.
  find_package(orocos_kdl REQUIRED)
  add_library(rhid_kdl_reference STATIC tests/support/kdl_reference.cpp)
  target_include_directories(rhid_kdl_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests/support ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(rhid_kdl_reference PUBLIC rhid_model_lib ${orocos_kdl_LIBRARIES} PRIVATE PkgConfig::URDFDOM)
  rhid_target_defaults(rhid_kdl_reference)
endif()
if(RHID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RHID_BUILD_BENCH)
  add_subdirectory(bench)
endif()
