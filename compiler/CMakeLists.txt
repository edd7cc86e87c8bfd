# The compiler depends on nothing but the standard library (docs/ARCHITECTURE.md §2).
file(GLOB SHADETRACE_COMPILER_SOURCES CONFIGURE_DEPENDS *.cpp passes/*.cpp)
add_library(shadetrace_compiler STATIC ${SHADETRACE_COMPILER_SOURCES})
target_link_libraries(shadetrace_compiler PUBLIC shadetrace_options)
# GCC 12 reports a false -Wrestrict inside libstdc++ for `"literal" + std::string`
# (GCC bug 105329); it is not about our code, so it is silenced for this target only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(shadetrace_compiler PRIVATE -Wno-restrict)
endif()
