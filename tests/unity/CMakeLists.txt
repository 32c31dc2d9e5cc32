# The Unity package's engine-independent C# (client/unity/Runtime minus the MonoBehaviours)
# compiled with Debian's mono-mcs and run under mono against a real footfall-server (label
# unity). P/Invoke finds libfootfall_client.so through LD_LIBRARY_PATH (DllImport name
# "footfall_client"), as Unity finds it in the package's Plugins folder.
find_program(FOOTFALL_MCS mcs)
find_program(FOOTFALL_MONO mono)
if(NOT FOOTFALL_MCS OR NOT FOOTFALL_MONO)
  message(WARNING "footfall: mcs or mono not found (Debian: mono-mcs mono-runtime, in "
                  "scripts/install-deps.sh); the unity tests are SKIPPED")
  return()
endif()

set(_unity_runtime ${PROJECT_SOURCE_DIR}/client/unity/Runtime)
# Everything in Runtime/ that does not touch UnityEngine (the MonoBehaviours are Footfall*.cs
# files that `using UnityEngine;` and are left out here).
set(_unity_sources
  ${_unity_runtime}/Native.cs
  ${_unity_runtime}/FootfallClient.cs
  ${_unity_runtime}/FootfallSession.cs
  ${_unity_runtime}/FootfallCharacters.cs
  ${_unity_runtime}/LevelBuilder.cs
  ${CMAKE_CURRENT_SOURCE_DIR}/FootfallTests.cs)
set(_unity_exe ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/footfall_unity_tests.exe)
add_custom_command(
  OUTPUT ${_unity_exe}
  COMMAND ${FOOTFALL_MCS} -unsafe -warnaserror -nologo -out:${_unity_exe} ${_unity_sources}
  DEPENDS ${_unity_sources}
  COMMENT "mcs: footfall_unity_tests.exe (client/unity/Runtime + tests/unity)"
  VERBATIM)
add_custom_target(footfall_unity_tests ALL DEPENDS ${_unity_exe})
add_dependencies(footfall_unity_tests footfall_client footfall-server)

# The layout of footfall.h's structs, compared by the test with Native.cs field for field.
add_executable(footfall_c_abi_layout c_abi_layout.c)
footfall_warnings(footfall_c_abi_layout)
set_target_properties(footfall_c_abi_layout PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_include_directories(footfall_c_abi_layout PRIVATE ${PROJECT_SOURCE_DIR}/client/include)
add_dependencies(footfall_unity_tests footfall_c_abi_layout)

add_test(NAME footfall_unity_mono
  COMMAND ${FOOTFALL_MONO} --debug ${_unity_exe} $<TARGET_FILE:footfall-server>
          $<TARGET_FILE:footfall_c_abi_layout>)
set_tests_properties(footfall_unity_mono PROPERTIES
  LABELS unity TIMEOUT 120
  ENVIRONMENT "LD_LIBRARY_PATH=$<TARGET_FILE_DIR:footfall_client>")
