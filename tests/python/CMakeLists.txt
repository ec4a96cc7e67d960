# Python/YADE tests: every tests/python/test_*.py is one ctest test, run by pytest with
# the package assembled in the build tree first on the path (no user site-packages).
# The tests write nothing outside the checkout: the caches of matplotlib, Mesa,
# fontconfig and IPython (started by YADE) live in build/home, pytest's tmp_path in
# build/tests/python/tmp-<test>, and no .pyc is written next to Debian's modules
# (scripts/check_footprint.sh checks this in CI). Other ctest tests that run Python
# use ELLIPACK_TEST_ENV too.
set(_home ${CMAKE_BINARY_DIR}/home)
set(ELLIPACK_TEST_ENV
  "PYTHONPATH=${ELLIPACK_PY_BUILD_DIR}" "ELLIPACK_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
  "ELLIPACK_BUILD_DIR=${CMAKE_BINARY_DIR}" "OMP_NUM_THREADS=1"
  "PYTHONNOUSERSITE=1" "PYTHONDONTWRITEBYTECODE=1"
  "XDG_CACHE_HOME=${_home}/cache" "XDG_CONFIG_HOME=${_home}/config"
  "MPLCONFIGDIR=${_home}/matplotlib" "IPYTHONDIR=${_home}/ipython")
file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t IN LISTS _py_tests)
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME py.${name}
           COMMAND ${ELLIPACK_PYTHON} -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/tmp-${name} ${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(py.${name} PROPERTIES
    ENVIRONMENT "${ELLIPACK_TEST_ENV}"
    TIMEOUT 900)
endforeach()
