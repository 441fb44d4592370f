# Configuration parsing (config.c): defaults, round trip, problem reports,
# overrides, and docs/CONFIG.md against config_doc() (regenerate it with
#   build/tests/test_config --write-doc docs/CONFIG.md).
add_executable(test_config test_config.c)
target_link_libraries(test_config PRIVATE eshelby_core)
target_compile_definitions(test_config PRIVATE ESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME test_config COMMAND test_config)
set_tests_properties(test_config PROPERTIES LABELS fast TIMEOUT 300)
