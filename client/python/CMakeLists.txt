# The Python package `footfall`, assembled at build/python/footfall (importable with
# PYTHONPATH=build/python, pip-installable from build/python): the sources of client/python/footfall
# plus the protobuf and gRPC stubs of proto/footfall/v1, generated here with protoc and
# grpc_python_plugin (Debian: protobuf-compiler, protobuf-compiler-grpc). Needs python3-grpcio,
# python3-protobuf and python3-numpy at run time.
#
# FOOTFALL_PYTHON: the interpreter the tests run with, the first of Debian's /usr/bin/python3 and
# the python3 on PATH (a pyenv or venv one) that imports grpc, google.protobuf and numpy.
find_program(FOOTFALL_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT FOOTFALL_PYTHON)
  find_package(Python3 COMPONENTS Interpreter)
  foreach(candidate /usr/bin/python3 ${Python3_EXECUTABLE})
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import grpc, google.protobuf, numpy"
                      RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(FOOTFALL_PYTHON "${candidate}" CACHE FILEPATH "python3 with grpc, protobuf, numpy")
        break()
      endif()
    endif()
  endforeach()
endif()
if(NOT FOOTFALL_PYTHON OR NOT FOOTFALL_GRPC_PYTHON_PLUGIN)
  message(WARNING "footfall: no python3 that imports grpc, google.protobuf and numpy, or no "
                  "grpc_python_plugin: the Python package (client/python) and its tests are not "
                  "built (scripts/install-deps.sh installs python3-grpcio, python3-protobuf, "
                  "python3-numpy, protobuf-compiler-grpc)")
  return()
endif()
message(STATUS "footfall: Python package with ${FOOTFALL_PYTHON}")

set(FOOTFALL_PYTHON_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "build/python")
set(_pkg "${FOOTFALL_PYTHON_DIR}/footfall")
set(_sources __init__.py _errors.py _wire.py client.py session.py types.py py.typed)
set(_outputs)
foreach(f IN LISTS _sources)
  add_custom_command(
    OUTPUT "${_pkg}/${f}"
    COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/footfall/${f}" "${_pkg}/${f}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/footfall/${f}")
  list(APPEND _outputs "${_pkg}/${f}")
endforeach()
add_custom_command(
  OUTPUT "${FOOTFALL_PYTHON_DIR}/pyproject.toml"
  COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml"
          "${FOOTFALL_PYTHON_DIR}/pyproject.toml"
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml")
list(APPEND _outputs "${FOOTFALL_PYTHON_DIR}/pyproject.toml")

# footfall/v1/*_pb2.py import each other as `footfall.v1.*`: generated into the package itself.
set(_proto_dir "${PROJECT_SOURCE_DIR}/proto")
file(WRITE "${_pkg}/v1/__init__.py" "\"\"\"Generated from proto/footfall/v1 at build time.\"\"\"\n")
set(_stubs)
set(_protos)
foreach(name types level placement)
  list(APPEND _protos "${_proto_dir}/footfall/v1/${name}.proto")
  list(APPEND _stubs "${_pkg}/v1/${name}_pb2.py" "${_pkg}/v1/${name}_pb2.pyi"
       "${_pkg}/v1/${name}_pb2_grpc.py")
endforeach()
add_custom_command(
  OUTPUT ${_stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_pkg}/v1"
  COMMAND protobuf::protoc --proto_path=${_proto_dir} --python_out=${FOOTFALL_PYTHON_DIR}
          --pyi_out=${FOOTFALL_PYTHON_DIR} --grpc_python_out=${FOOTFALL_PYTHON_DIR}
          --plugin=protoc-gen-grpc_python=${FOOTFALL_GRPC_PYTHON_PLUGIN} ${_protos}
  DEPENDS ${_protos} protobuf::protoc
  COMMENT "protoc (python, grpc_python) footfall/v1")
list(APPEND _outputs ${_stubs})
add_custom_target(footfall_python ALL DEPENDS ${_outputs})
