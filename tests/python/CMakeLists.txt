# Python/YADE tests: every tests/python/test_*.py is one ctest test, run by pytest with
# the package assembled in the build tree first on the path.
file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t IN LISTS _py_tests)
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME py.${name}
           COMMAND ${ELLIPACK_PYTHON} -m pytest -q -p no:cacheprovider ${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(py.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${ELLIPACK_PY_BUILD_DIR};ELLIPACK_SOURCE_DIR=${CMAKE_SOURCE_DIR};ELLIPACK_BUILD_DIR=${CMAKE_BINARY_DIR};OMP_NUM_THREADS=1"
    TIMEOUT 900)
endforeach()
# the yade.mpy test runs 8 YADE processes, 3 ranks at a time on oversubscribed cores
# (890 s on the shared 2-core machine under a load of ~10)
if(TEST py.test_mpy)
  set_tests_properties(py.test_mpy PROPERTIES TIMEOUT 1800)
endif()
