# libFuzzer target for the config loader (TOML text -> Config, dump round trip).
headbooth_add_fuzzer(NAME config SOURCES ${CMAKE_CURRENT_LIST_DIR}/config_fuzz.cpp
                     LIBS headbooth::config)
