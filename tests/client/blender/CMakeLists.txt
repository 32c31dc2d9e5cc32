# The Blender add-on, headless (Debian's blender 3.4), against a real server: installs the zip,
# generates a ground and a walking armature, bakes, checks the soles with BVHTree.ray_cast.
# Label `blender`. BLENDER_USER_* keep the add-on install inside the build tree.
find_program(FOOTFALL_BLENDER blender)
if(NOT TARGET footfall_blender_addon OR NOT FOOTFALL_BLENDER)
  message(WARNING "footfall: no blender or no add-on zip: the Blender test (label blender) is "
                  "left out (scripts/install-deps.sh installs blender)")
  return()
endif()
set(_user "${CMAKE_CURRENT_BINARY_DIR}/blender_user")
add_test(NAME footfall_blender_bake
  COMMAND ${FOOTFALL_BLENDER} -b --factory-startup --python-exit-code 1
          --python ${CMAKE_CURRENT_SOURCE_DIR}/bake_test.py --
          --zip ${FOOTFALL_BLENDER_ZIP}
          --server ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/footfall-server
          --tmp ${CMAKE_CURRENT_BINARY_DIR}/bake_tmp)
set_tests_properties(footfall_blender_bake PROPERTIES
  LABELS blender TIMEOUT 180
  ENVIRONMENT "BLENDER_USER_SCRIPTS=${_user}/scripts;BLENDER_USER_CONFIG=${_user}/config;PYTHONDONTWRITEBYTECODE=1"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError")
