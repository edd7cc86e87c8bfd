find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
file(GLOB SHADETRACE_APPS_SOURCES CONFIGURE_DEPENDS lib/*.cpp)
add_library(shadetrace_apps STATIC ${SHADETRACE_APPS_SOURCES})
target_link_libraries(shadetrace_apps PUBLIC shadetrace_runtime shadetrace_nn shadetrace_compiler
  CLI11::CLI11 nlohmann_json::nlohmann_json)

foreach(app shadec train infer texgen gallery denoise_report)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${app}.cpp)
    add_executable(${app} ${app}.cpp)
    target_link_libraries(${app} PRIVATE shadetrace_apps)
  endif()
endforeach()
