# pytest (Debian's python3-pytest) over the assembled package at build/python, against real
# footfall-servers on port 0 (conftest.py). One ctest test per file, label `python`.
if(NOT TARGET footfall_python)
  message(WARNING "footfall: the Python package is not built: its tests (label python) are left out")
  return()
endif()
foreach(name levels stream errors security)
  add_test(NAME footfall_python_${name}
    COMMAND ${FOOTFALL_PYTHON} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(footfall_python_${name} PROPERTIES
    LABELS python TIMEOUT 120
    ENVIRONMENT "PYTHONPATH=${FOOTFALL_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;FOOTFALL_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
endforeach()
