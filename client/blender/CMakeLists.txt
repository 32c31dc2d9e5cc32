# The Blender add-on as an installable zip, build/blender/footfall_blender.zip: the sources of
# client/blender/footfall_blender plus the assembled Python package (build/python/footfall, its
# generated stubs included) in footfall_blender/vendor/. Blender (Debian's blender 3.4 runs on the
# system Python) must import grpc and numpy: python3-grpcio, python3-numpy.
if(NOT TARGET footfall_python)
  message(WARNING "footfall: the Python package is not built: no Blender add-on zip")
  return()
endif()
set(FOOTFALL_BLENDER_DIR "${CMAKE_BINARY_DIR}/blender" CACHE INTERNAL "build/blender")
set(FOOTFALL_BLENDER_ZIP "${FOOTFALL_BLENDER_DIR}/footfall_blender.zip" CACHE INTERNAL "the add-on")
set(_src "${CMAKE_CURRENT_SOURCE_DIR}/footfall_blender")
set(_addon_sources __init__.py bake.py frames.py ui.py)
set(_deps)
foreach(f IN LISTS _addon_sources)
  list(APPEND _deps "${_src}/${f}")
endforeach()
file(GLOB _package_sources "${PROJECT_SOURCE_DIR}/client/python/footfall/*.py"
     "${PROJECT_SOURCE_DIR}/proto/footfall/v1/*.proto")
set(_stage "${FOOTFALL_BLENDER_DIR}/footfall_blender")
add_custom_command(
  OUTPUT "${FOOTFALL_BLENDER_ZIP}"
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${_stage}" "${FOOTFALL_BLENDER_ZIP}"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_stage}/vendor"
  COMMAND ${CMAKE_COMMAND} -E copy ${_deps} "${_stage}/"
  COMMAND ${CMAKE_COMMAND} -E copy_directory "${FOOTFALL_PYTHON_DIR}/footfall"
          "${_stage}/vendor/footfall"
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${_stage}/vendor/footfall/__pycache__"
          "${_stage}/vendor/footfall/v1/__pycache__"
  COMMAND ${CMAKE_COMMAND} -E tar cf "${FOOTFALL_BLENDER_ZIP}" --format=zip footfall_blender
  WORKING_DIRECTORY "${FOOTFALL_BLENDER_DIR}"
  DEPENDS ${_deps} ${_package_sources} footfall_python
  COMMENT "footfall_blender.zip (Blender add-on)")
add_custom_target(footfall_blender_addon ALL DEPENDS "${FOOTFALL_BLENDER_ZIP}")
