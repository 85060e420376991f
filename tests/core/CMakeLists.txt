headbooth_add_gtest(NAME test_core SOURCES view_test.cpp mesh_test.cpp image_test.cpp rasterizer_test.cpp
    normal_map_test.cpp
    LIBS headbooth::pipeline_core LABELS unit)
