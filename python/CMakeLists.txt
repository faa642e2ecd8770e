# keel's Python module (docs/python.md): `import keel` on the same library. Built for the
# interpreter KEEL_PYTHON (default the Debian /usr/bin/python3, whose numpy the tests use; the
# first python3 on PATH may be another one). The package is assembled in BUILD/python/keel:
# PYTHONPATH=BUILD/python python3 -c "import keel".
set(KEEL_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter the module is built for")
set(Python_EXECUTABLE ${KEEL_PYTHON} CACHE FILEPATH "" FORCE)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)  # Debian pybind11-dev
pybind11_add_module(keel_python MODULE module.cpp bind_lti.cpp bind_studies.cpp
                    bind_solve.cpp)
set_target_properties(keel_python PROPERTIES OUTPUT_NAME _keel
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/keel)
target_include_directories(keel_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(keel_python PRIVATE keel_benchmarks keel_studies keel_warnings)
foreach(f __init__.py __main__.py)
  configure_file(keel/${f} ${CMAKE_BINARY_DIR}/python/keel/${f} COPYONLY)
endforeach()
keel_unity_build(keel_python 3)
