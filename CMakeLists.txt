cmake_minimum_required(VERSION 3.25)
project(shadetrace LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# -march=native: the nn and executor kernels are written for the machine they run on
# (AVX-512 here). No -ffast-math anywhere: traces are full of NaN/Inf and isnan must work.
option(SHADETRACE_NATIVE "build with -march=native" ON)
add_library(shadetrace_options INTERFACE)
# -ffp-contract=off: GNU C++ fuses a*b+c into one FMA by default, which changes float
# results between the interpreter, constant folding and the executor. GLSL semantics
# here are step-by-step IEEE single precision; kernels that want FMA call it explicitly.
target_compile_options(shadetrace_options INTERFACE -Wall -Wextra -ffp-contract=off)
if(SHADETRACE_NATIVE)
  target_compile_options(shadetrace_options INTERFACE -march=native)
endif()
target_include_directories(shadetrace_options INTERFACE ${PROJECT_SOURCE_DIR})

find_package(Threads REQUIRED)

add_subdirectory(compiler)
add_subdirectory(runtime)
add_subdirectory(nn)
add_subdirectory(apps)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
