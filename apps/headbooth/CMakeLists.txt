include(GNUInstallDirs)
# The `headbooth` CLI: main.cpp plus one cmd_<group>.cpp per subcommand group. Each command file
# registers itself through command.h, so adding a command touches no shared file.
file(GLOB HEADBOOTH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(headbooth ${HEADBOOTH_CLI_SOURCES})
target_include_directories(headbooth PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headbooth PRIVATE headbooth::config headbooth::pipeline headbooth::synth
    headbooth::capture headbooth::display headbooth::booth CLI11::CLI11)
install(TARGETS headbooth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
