# The runtime knows the compiler's Program, pixels and files; nothing of learning.
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(glm REQUIRED)
file(GLOB SHADETRACE_RUNTIME_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(shadetrace_runtime STATIC ${SHADETRACE_RUNTIME_SOURCES})
target_link_libraries(shadetrace_runtime
  PUBLIC shadetrace_compiler shadetrace_options TBB::tbb glm::glm
  PRIVATE embree OpenImageIO::OpenImageIO OpenEXR::OpenEXR)
