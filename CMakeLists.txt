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

# libFuzzer harnesses (fuzz/README.md). Every library is then built with ASan + UBSan and
# the fuzzer's coverage instrumentation, so a report in any of them stops the run; use a
# build folder of its own (scripts/fuzz.sh uses build-fuzz/).
option(SHADETRACE_FUZZ "build the libFuzzer harnesses in fuzz/ (clang only)" OFF)
if(SHADETRACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SHADETRACE_FUZZ needs clang (libFuzzer): configure with CC=clang-14 CXX=clang++-14")
  endif()
  # -fno-sanitize-recover: a UBSan report must end the run as a crash, not scroll past.
  target_compile_options(shadetrace_options INTERFACE -fsanitize=address,undefined -fsanitize=fuzzer-no-link
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(shadetrace_options INTERFACE -fsanitize=address,undefined)
endif()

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
if(SHADETRACE_FUZZ)
  add_subdirectory(fuzz)
endif()
