# Google Benchmark programs, one per stage: bench/bench_<stage>.cpp -> build/bin/bench_<stage>.
file(GLOB _bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_src IN LISTS _bench_sources)
    get_filename_component(_name ${_src} NAME_WE)
    add_executable(${_name} ${_src})
    target_link_libraries(${_name} PRIVATE headbooth::pipeline headbooth::synth headbooth::capture
        headbooth::display headbooth::booth benchmark::benchmark)
endforeach()
