# `headbooth process` end to end (CLI), bad inputs, reports against docs/report.schema.json, and
# the booth's PipelineSessionProcessor on a stored session.
headbooth_add_gtest(NAME test_process SOURCES process_test.cpp
    LIBS headbooth::pipeline headbooth::booth headbooth::config LABELS integration e2e TIMEOUT 900)
add_dependencies(test_process headbooth)

# pipeline::configHash (the hash batch compares): keys and calibration files.
headbooth_add_gtest(NAME test_config_hash SOURCES config_hash_test.cpp
    LIBS headbooth::pipeline headbooth::config LABELS unit TIMEOUT 60)

# report.json's texture metrics and the TextureFilled warning (the facade's internal header).
headbooth_add_gtest(NAME test_texture_warning SOURCES texture_warning_test.cpp
    LIBS headbooth::pipeline LABELS unit TIMEOUT 60)
target_include_directories(test_texture_warning PRIVATE ${CMAKE_SOURCE_DIR}/pipeline/src/pipeline)
