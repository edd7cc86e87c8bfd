# The compiler depends on nothing but the standard library (DESIGN.md).
file(GLOB SHADETRACE_COMPILER_SOURCES CONFIGURE_DEPENDS *.cpp passes/*.cpp)
add_library(shadetrace_compiler STATIC ${SHADETRACE_COMPILER_SOURCES})
target_link_libraries(shadetrace_compiler PUBLIC shadetrace_options)
