# libFuzzer targets for the session store (scan of a hostile sessions root) and for what batch
# reads from a session (capture.json, report.json, directory name). The two booth sources are
# compiled into the targets (instrumented) so that the fuzz tree need not build the pipeline.
foreach(_target batch_manifest session_scan)
    headbooth_add_fuzzer(NAME ${_target}
        SOURCES ${CMAKE_CURRENT_LIST_DIR}/${_target}_fuzz.cpp
                ${CMAKE_SOURCE_DIR}/booth/src/session_store.cpp
                ${CMAKE_SOURCE_DIR}/booth/src/batch.cpp
        LIBS headbooth::config)
    target_include_directories(fuzz_${_target} PRIVATE ${CMAKE_SOURCE_DIR}/booth/include)
endforeach()
