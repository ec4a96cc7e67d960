# Locate Debian's YADE binaries and the matching headers, and derive the compile
# definitions from YADE's own feature list (doc/design.md §1). Sets:
#   YADE_LIBDIR, YADE_VERSION, YADE_FEATURES, YADE_HEADERS,
#   YADE_DEFINITIONS (list), YADE_COMPILE_OPTIONS (list), YADE_NEEDS_{OPENMP,MPI,CGAL,OPENGL}
set(ELLIPACK_PYTHON /usr/bin/python3 CACHE FILEPATH "Python interpreter YADE runs with (Debian's)")
set(ELLIPACK_SUPPORTED_YADE_VERSIONS "2023.02a" CACHE STRING "YADE versions this build supports")

if(NOT YADE_LIBDIR)
  file(GLOB _yade_cfg /usr/lib/*/yade-double/py/yade/config.py /usr/lib/yade-double/py/yade/config.py)
  if(NOT _yade_cfg)
    message(FATAL_ERROR "YADE not found (no */yade-double/py/yade/config.py). Run: bash scripts/setup.sh")
  endif()
  list(GET _yade_cfg 0 _yade_cfg)
  get_filename_component(_d "${_yade_cfg}" DIRECTORY)   # py/yade
  get_filename_component(_d "${_d}" DIRECTORY)          # py
  get_filename_component(YADE_LIBDIR "${_d}" DIRECTORY)
endif()
set(YADE_LIBDIR "${YADE_LIBDIR}" CACHE PATH "YADE library folder (holds libyade.so and py/)")

# Read version and features from YADE's config.py without booting YADE.
execute_process(
  COMMAND ${ELLIPACK_PYTHON} -c "import os; ns={'__file__':'x'}; exec(open('${YADE_LIBDIR}/py/yade/config.py').read(), ns); print(ns['version']); print(';'.join(ns['features'])); print(ns['highPrecisionBits'])"
  OUTPUT_VARIABLE _yade_out RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "Cannot read ${YADE_LIBDIR}/py/yade/config.py with ${ELLIPACK_PYTHON}")
endif()
string(REPLACE "\n" "|" _yade_out "${_yade_out}")
string(REPLACE "|" ";" _parts "${_yade_out}")
list(GET _parts 0 YADE_VERSION)
list(LENGTH _parts _n)
math(EXPR _last "${_n} - 1")
list(GET _parts ${_last} YADE_REAL_BITS)
list(SUBLIST _parts 1 ${_n} YADE_FEATURES)
list(REMOVE_AT YADE_FEATURES -1)
list(REMOVE_DUPLICATES YADE_FEATURES)

if(NOT YADE_VERSION IN_LIST ELLIPACK_SUPPORTED_YADE_VERSIONS)
  message(FATAL_ERROR "YADE ${YADE_VERSION} in ${YADE_LIBDIR} is not supported by ellipack "
                      "(supported: ${ELLIPACK_SUPPORTED_YADE_VERSIONS}); class layouts were checked only for those.")
endif()
if(NOT YADE_REAL_BITS EQUAL 64)
  message(FATAL_ERROR "YADE built with ${YADE_REAL_BITS}-bit Real; ellipack supports the double build (yade-double) only")
endif()
if("VECTORIZE" IN_LIST YADE_FEATURES)
  message(FATAL_ERROR "YADE built with VECTORIZE: unsupported (the Eigen alignment defines would differ)")
endif()

# feature -> definitions, exactly as YADE's CMakeLists.txt adds them
set(_map_LOGGER "YADE_BOOST_LOG;BOOST_LOG_DYN_LINK")
set(_map_USEFUL_ERRORS "")
set(_map_OPENMP "YADE_OPENMP")
set(_map_QT5 "YADE_OPENGL;YADE_QT5;QT_NO_KEYWORDS")
set(_map_MPI "YADE_MPI")
set(_map_CGAL "YADE_CGAL;CGAL_DISABLE_ROUNDING_MATH_CHECK")
set(_map_VTK "YADE_VTK")
set(_map_GTS "YADE_GTS")
set(_map_PFVFLOW "FLOW_ENGINE")
set(_map_LINSOLV "LINSOLV")
set(_map_TWOPHASEFLOW "TWOPHASEFLOW")
set(_map_LS_DEM "YADE_LS_DEM")
set(_map_FEMLIKE "YADE_FEM")
set(_map_GL2PS "YADE_GL2PS")
set(_map_LBMFLOW "LBM_ENGINE")
set(_map_THERMAL "THERMAL")
set(_map_PARTIALSAT "PARTIALSAT")
set(_map_POTENTIAL_PARTICLES "YADE_POTENTIAL_PARTICLES")
set(_map_COMPLEX_MP "YADE_COMPLEX_MP")

set(YADE_DEFINITIONS YADE_REAL_BIT=64 YADE_REAL_DEC=15 YADE_ODEINT MAX_LOG_LEVEL=5
    EIGEN_DONT_VECTORIZE EIGEN_DONT_ALIGN EIGEN_DISABLE_UNALIGNED_ARRAY_ASSERT)
set(YADE_COMPILE_OPTIONS "")
foreach(f IN LISTS YADE_FEATURES)
  if(NOT DEFINED _map_${f})
    message(FATAL_ERROR "YADE feature '${f}' is unknown to ellipack: its compile definitions (and so the class "
                        "layouts) cannot be derived. Add it to cmake/FindYade.cmake after checking YADE's CMakeLists.txt.")
  endif()
  list(APPEND YADE_DEFINITIONS ${_map_${f}})
endforeach()
list(REMOVE_DUPLICATES YADE_DEFINITIONS)
foreach(_f OPENMP MPI CGAL)
  set(YADE_NEEDS_${_f} OFF)
  if("${_f}" IN_LIST YADE_FEATURES)
    set(YADE_NEEDS_${_f} ON)
  endif()
endforeach()
if(YADE_NEEDS_CGAL)
  list(APPEND YADE_COMPILE_OPTIONS -frounding-math)
endif()

# scripts/setup.sh unpacks them into $ELLIPACK_CACHE/yade-2025.2.0 (default: .cache/ in the
# checkout); scripts/build.sh passes -DYADE_HEADERS explicitly.
if(DEFINED ENV{ELLIPACK_CACHE} AND NOT "$ENV{ELLIPACK_CACHE}" STREQUAL "")
  get_filename_component(_yade_headers_default "$ENV{ELLIPACK_CACHE}/yade-2025.2.0" ABSOLUTE)
else()
  set(_yade_headers_default "${CMAKE_SOURCE_DIR}/.cache/yade-2025.2.0")
endif()
set(YADE_HEADERS "${_yade_headers_default}" CACHE PATH "YADE C++ headers (from Debian's yade 2025.2.0 source package)")
if(NOT EXISTS "${YADE_HEADERS}/core/Scene.hpp")
  message(FATAL_ERROR "YADE headers not found in ${YADE_HEADERS}. Run: bash scripts/setup.sh "
                      "(with the same ELLIPACK_CACHE), or pass -DYADE_HEADERS=<folder>")
endif()
message(STATUS "YADE ${YADE_VERSION} in ${YADE_LIBDIR}; features: ${YADE_FEATURES}")
message(STATUS "YADE headers: ${YADE_HEADERS}")
