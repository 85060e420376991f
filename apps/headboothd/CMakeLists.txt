# headboothd — the booth daemon (docs/architecture.md §8). Thin main; the logic is headbooth::booth
# (daemon.h).
include(GNUInstallDirs)
add_executable(headboothd main.cpp)
target_link_libraries(headboothd PRIVATE headbooth::booth CLI11::CLI11)
install(TARGETS headboothd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
