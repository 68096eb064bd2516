# One executable; every subcommand in its own file.
file(GLOB FOEGROUND_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(foeground_cli ${FOEGROUND_TOOL_SOURCES})
set_target_properties(foeground_cli PROPERTIES OUTPUT_NAME foeground)
target_include_directories(foeground_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(foeground_cli PRIVATE foeground CLI11::CLI11)
target_compile_options(foeground_cli PRIVATE -Wall -Wextra)
