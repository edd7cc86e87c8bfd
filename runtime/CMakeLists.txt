# The runtime knows the compiler's Program, pixels and files; nothing of learning.
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
# Debian's OpenImageIOConfig.cmake names /usr/include/opencv4 (not installed without
# OpenCV), so take OpenImageIO through pkg-config instead.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenEXR REQUIRED)
find_package(glm REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
file(GLOB SHADETRACE_RUNTIME_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(shadetrace_runtime STATIC ${SHADETRACE_RUNTIME_SOURCES})
target_link_libraries(shadetrace_runtime
  PUBLIC shadetrace_compiler shadetrace_options TBB::tbb glm::glm ${CMAKE_DL_LIBS}
  PRIVATE embree OpenEXR::OpenEXR ZLIB::ZLIB PNG::PNG)
# OpenImageIO lives in a module of its own, loaded when an image file is first read or
# written (runtime/oiio/image_module.h says why). It lands in <build>/lib, which the runtime
# finds from any executable in <build>/<folder>/; the absolute path is the fallback.
add_library(shadetrace_oiio MODULE oiio/image_module.cpp)
target_link_libraries(shadetrace_oiio PRIVATE shadetrace_options PkgConfig::OIIO)
set_target_properties(shadetrace_oiio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
target_compile_definitions(shadetrace_runtime PRIVATE SHADETRACE_OIIO_MODULE="$<TARGET_FILE:shadetrace_oiio>")
add_dependencies(shadetrace_runtime shadetrace_oiio)
# Value-preserving: nothing here reads errno or the floating-point exception flags. Without
# them GCC keeps std::sqrt and every `c ? x - 1 : x` on a float scalar (a trap could be
# observed), which leaves most lane loops unvectorised on a CPU without AVX-512's masks.
target_compile_options(shadetrace_runtime PRIVATE -fno-math-errno -fno-trapping-math)
