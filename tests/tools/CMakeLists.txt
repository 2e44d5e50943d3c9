# cgal-mesh-check: an independent CGAL count of a mesh's manifoldness, orientation, genus and
# self-intersections (header-only CGAL from libcgal-dev; one translation unit). Built only when
# CGAL is found, so the main build neither needs nor waits for it otherwise.
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(cgal-mesh-check cgal_mesh_check.cpp)
  target_compile_options(cgal-mesh-check PRIVATE ${REFINE_WARNINGS})
  target_link_libraries(cgal-mesh-check PRIVATE CGAL::CGAL)
else()
  message(STATUS "CGAL not found (libcgal-dev): no cgal-mesh-check, no RealScans tests")
endif()
