include(GoogleTest)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpu/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/renderer/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/harness.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/test_corpus.cpp)
add_executable(slicecast_tests ${TEST_SOURCES})
target_link_libraries(slicecast_tests PRIVATE slicecast_renderer GTest::gtest_main)
target_compile_definitions(slicecast_tests PRIVATE SLICECAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Validation layers on in every test; any error-severity message fails the test that caused it.
gtest_discover_tests(slicecast_tests NO_PRETTY_VALUES PROPERTIES ENVIRONMENT "SLICECAST_VALIDATION=1" DISCOVERY_TIMEOUT 60)
add_test(NAME cli.bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh $<TARGET_FILE:slicecast> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.bad_input PROPERTIES ENVIRONMENT "SLICECAST_VALIDATION=1")
add_test(NAME cli.fli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/fli.sh $<TARGET_FILE:slicecast>)
add_test(NAME cli.sequence COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sequence.sh $<TARGET_FILE:slicecast>)
add_test(NAME cli.sort_last COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sort_last.sh $<TARGET_FILE:slicecast>)
set_tests_properties(cli.sort_last PROPERTIES ENVIRONMENT "SLICECAST_VALIDATION=1")
add_test(NAME cli.register COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/register.sh $<TARGET_FILE:slicecast>)
set_tests_properties(cli.register PROPERTIES ENVIRONMENT "SLICECAST_VALIDATION=1")
add_test(NAME cli.sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep.sh $<TARGET_FILE:slicecast> ${CMAKE_SOURCE_DIR})
# tests/python/: the module through pytest, the built module first on the path, the CLI beside it.
if(SLICECAST_PYTHON)
  add_test(NAME python COMMAND ${CMAKE_COMMAND} -E env SLICECAST_VALIDATION=1 PYTHONPATH=$<TARGET_FILE_DIR:slicecast_python>
    SLICECAST_BIN=$<TARGET_FILE:slicecast> ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
endif()
