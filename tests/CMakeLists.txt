# One GoogleTest binary per folder under test; each *_test.cpp in it is a suite.
# Tests run from the repository root so they can read shaders/ and tests/data/.
function(shadetrace_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  set(target ${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE SHADETRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHADETRACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${target} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# Some tests write and read images with OpenImageIO directly, independently of the runtime
# (which loads it as a module only when it needs it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenEXR REQUIRED)

shadetrace_test_folder(compiler shadetrace_compiler)
shadetrace_test_folder(runtime shadetrace_runtime PkgConfig::TEST_OIIO OpenEXR::OpenEXR)
shadetrace_test_folder(nn shadetrace_nn)
# The nn suite once more with the generic kernels forced (nn/simd.h): on a CPU with AVX-512 the
# default run takes the AVX-512 path, and this one keeps the portable path tested too.
gtest_discover_tests(nn_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TEST_PREFIX "generic_kernels."
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT SHADETRACE_SIMD=generic)
shadetrace_test_folder(apps shadetrace_apps PkgConfig::TEST_OIIO OpenEXR::OpenEXR)
if(MPIEXEC_EXECUTABLE)  # found with MPI by apps/ (a cache variable)
  target_compile_definitions(apps_tests PRIVATE SHADETRACE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# Helper programs the tests drive (e.g. the Mesa reference renderer).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()
