find_package(GTest REQUIRED)
include(GoogleTest)
function(refine_test name)
  add_executable(${name} ${name}.cpp test_support.cpp)
  target_compile_options(${name} PRIVATE ${REFINE_WARNINGS})
  target_link_libraries(${name} PRIVATE refine_core GTest::gtest_main ${ARGN})
  # The end-to-end tests run the real executables, found through these paths.
  target_compile_definitions(${name} PRIVATE
    REFINE_MESH_BIN="$<TARGET_FILE:refine-mesh>" MAKE_PHANTOM_BIN="$<TARGET_FILE:make-phantom>"
    TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}" BUILD_DIR="${CMAKE_BINARY_DIR}")
  add_dependencies(${name} refine-mesh make-phantom)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

refine_test(test_edge_detector)
refine_test(test_quality)
refine_test(test_mesh_io)
refine_test(test_volume_io refine_itkio ZLIB::ZLIB)
refine_test(test_ops)
refine_test(test_protocol)
refine_test(test_cli)
refine_test(test_remesh)
refine_test(test_isosurface)
refine_test(test_qc)
