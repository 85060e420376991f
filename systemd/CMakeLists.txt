# Unit files are configured from the *.in templates here by the booth/batch work.
file(GLOB _units CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.in)
