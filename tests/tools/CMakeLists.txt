# cgal-mesh-check: an independent CGAL count of a mesh's manifoldness, orientation, genus and
# self-intersections (header-only CGAL from libcgal-dev; one translation unit). Built only when
# CGAL is found, so the main build neither needs nor waits for it otherwise.
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(cgal-mesh-check cgal_mesh_check.cpp)
  target_compile_options(cgal-mesh-check PRIVATE ${REFINE_WARNINGS})
  target_link_libraries(cgal-mesh-check PRIVATE CGAL::CGAL)
  # The checker on small meshes whose answers are known by construction.
  add_test(NAME CgalMeshCheck.known_meshes
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_cgal_mesh_check.py
                   $<TARGET_FILE:cgal-mesh-check> ${CMAKE_CURRENT_BINARY_DIR}/known_meshes)
else()
  message(STATUS "CGAL not found (libcgal-dev): no cgal-mesh-check, no RealScans tests")
endif()
