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
file(GLOB SHADETRACE_RUNTIME_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(shadetrace_runtime STATIC ${SHADETRACE_RUNTIME_SOURCES})
target_link_libraries(shadetrace_runtime
  PUBLIC shadetrace_compiler shadetrace_options TBB::tbb glm::glm
  PRIVATE embree PkgConfig::OIIO OpenEXR::OpenEXR ZLIB::ZLIB)
# Value-preserving: nothing here reads errno or the floating-point exception flags. Without
# them GCC keeps std::sqrt and every `c ? x - 1 : x` on a float scalar (a trap could be
# observed), which leaves most lane loops unvectorised on a CPU without AVX-512's masks.
target_compile_options(shadetrace_runtime PRIVATE -fno-math-errno -fno-trapping-math)
