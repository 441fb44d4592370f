# HDF5 output (h5out.c): the C round-trip and reopen test, and the Python test
# that kills a writer (h5out_crash) with SIGKILL and reads what it left, then
# runs scripts/plot_biaxial.py on test_h5out's synthetic file. The Python must
# have h5py, numpy and matplotlib: ESHELBY_PYTHON, set in the top CMakeLists.txt.
add_executable(test_h5out test_h5out.c)
target_link_libraries(test_h5out PRIVATE eshelby_core)
add_executable(h5out_crash h5out_crash.c)
target_link_libraries(h5out_crash PRIVATE eshelby_core)
add_test(NAME test_h5out COMMAND test_h5out)
add_test(NAME test_h5out_py
  COMMAND ${ESHELBY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_h5out.py
          $<TARGET_FILE:test_h5out> $<TARGET_FILE:h5out_crash>)
set_tests_properties(test_h5out test_h5out_py PROPERTIES LABELS fast TIMEOUT 300)
