# The find_package smoke test: installs only the "client" component of BUILD_DIR into a fresh
# prefix, checks that no installed header includes gRPC or protobuf, then configures, builds and
# runs tests/client/consumer against that prefix with find_package(footfall CONFIG REQUIRED).
# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DGENERATOR=... -P find_package_smoke.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "${var} is not set")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
run("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}" --component client)

file(GLOB_RECURSE headers "${prefix}/include/*")
if(NOT headers)
  message(FATAL_ERROR "no headers installed under ${prefix}/include")
endif()
foreach(header IN LISTS headers)
  file(STRINGS "${header}" includes REGEX "#include [<\"](grpc|google/protobuf|footfall/v1)")
  if(includes)
    message(FATAL_ERROR "${header} exposes gRPC/protobuf: ${includes}")
  endif()
endforeach()
if(NOT EXISTS "${prefix}/lib/cmake/footfall/footfallConfig.cmake" AND
   NOT EXISTS "${prefix}/lib64/cmake/footfall/footfallConfig.cmake")
  file(GLOB_RECURSE configs "${prefix}/*footfallConfig.cmake")
  if(NOT configs)
    message(FATAL_ERROR "footfallConfig.cmake not installed")
  endif()
endif()

run("configure consumer" ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}" -DCMAKE_BUILD_TYPE=Release)
run("build consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("run consumer" "${WORK_DIR}/build/consumer")
if(NOT last_output MATCHES "consumer: ok")
  message(FATAL_ERROR "consumer printed: ${last_output}")
endif()
run("run consumer_c" "${WORK_DIR}/build/consumer_c")
if(NOT last_output MATCHES "consumer_c: ok")
  message(FATAL_ERROR "consumer_c printed: ${last_output}")
endif()
message(STATUS "find_package(footfall) smoke test passed: ${prefix}")
file(REMOVE_RECURSE "${WORK_DIR}")
