find_package(GTest REQUIRED)
include(GoogleTest)
# The helpers every suite shares, compiled once (they include the mesh and the protocol).
add_library(refine_test_support STATIC test_support.cpp)
target_compile_options(refine_test_support PRIVATE ${REFINE_WARNINGS})
target_link_libraries(refine_test_support PUBLIC refine_core GTest::gtest)
# The end-to-end tests run the real executables, found through these paths.
target_compile_definitions(refine_test_support PUBLIC
  REFINE_MESH_BIN="$<TARGET_FILE:refine-mesh>" MAKE_PHANTOM_BIN="$<TARGET_FILE:make-phantom>"
  TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}" BUILD_DIR="${CMAKE_BINARY_DIR}")

function(refine_test name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE ${REFINE_WARNINGS})
  target_link_libraries(${name} PRIVATE refine_test_support GTest::gtest_main ZLIB::ZLIB ${ARGN})
  add_dependencies(${name} refine-mesh make-phantom)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

refine_test(test_edge_detector)
refine_test(test_held_back_retry)
refine_test(test_curved_edge_profile)
refine_test(test_phantom)
refine_test(test_shape_model)
refine_test(test_inaccuracy_cache)
refine_test(test_blur_estimator)
refine_test(test_wall_fit)
refine_test(test_quality)
refine_test(test_mesh_io)
refine_test(test_mesh_read_vtp)
refine_test(test_volume_io refine_itkio)
refine_test(test_volume_inputs refine_itkio)
refine_test(test_volume_types refine_itkio)
refine_test(test_dicom_series refine_itkio ${GDCM_COMMON_LIBRARY} ${GDCM_DSED_LIBRARY})
# The tests damage series with GDCM itself.
target_include_directories(test_dicom_series SYSTEM PRIVATE ${GDCM_INCLUDE_DIR})
refine_test(test_ops)
refine_test(test_mesh_state)
refine_test(test_protocol)
refine_test(test_cli)
refine_test(test_remesh)
refine_test(test_isosurface)
refine_test(test_topology_control)
refine_test(test_qc PNG::PNG nlohmann_json::nlohmann_json)
refine_test(test_repair)
refine_test(test_winding_index)
refine_test(test_surface_grid)
refine_test(test_half_edge_build)
refine_test(test_handle_cut)
refine_test(test_hole_filling)
refine_test(test_hole_zipping)
refine_test(test_untangle)
refine_test(test_disk_excision)
refine_test(test_angle_repair)
refine_test(test_cli_contract)
refine_test(test_cli_inputs refine_itkio)
refine_test(test_cli_options)
refine_test(test_report)
refine_test(test_world_space refine_itkio)

add_subdirectory(tools)

# The Snakemake workflow through sbatch on a single-node Slurm started for the test (issue 16);
# skipped (exit 77) where slurm-wlm, munge or snakemake is missing or the test does not run as
# root. Every daemon it starts is stopped when it ends, whatever the outcome.
add_test(NAME Workflow.SlurmSingleNode
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/single_node_slurm.sh
                 ${CMAKE_BINARY_DIR}/slurm_test/cluster
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/workflow_through_sbatch.sh
                 ${CMAKE_BINARY_DIR}/slurm_test/run $<TARGET_FILE:refine-mesh>
                 $<TARGET_FILE:make-phantom> ${CMAKE_SOURCE_DIR}/apps/workflow)
set_tests_properties(Workflow.SlurmSingleNode PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                     PROCESSORS 2)

# The real-scan bench (issue 11, tests/real_scans/README.md): refine-mesh on meshes that VTK and
# scikit-image make from Debian's ch2 MR head (mricron-data) and CGAL's skull CT (libcgal-demo),
# checked with cgal-mesh-check. On wherever CGAL is found (the test command installs it).
option(REFINE_REAL_SCAN_TESTS "Run the real-scan tests (RealScans.*; needs libcgal-dev, \
mricron-data, libcgal-demo, python3-vtk9, python3-nibabel; python3-scipy and python3-skimage \
for three cases, skipped without them)" ON)
if(REFINE_REAL_SCAN_TESTS AND NOT TARGET cgal-mesh-check)
  message(WARNING "RealScans tests skipped: CGAL not found (apt-get install libcgal-dev)")
elseif(REFINE_REAL_SCAN_TESTS)
  set(real_scans_dir ${CMAKE_BINARY_DIR}/real_scans)
  set(real_scans /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/real_scans/run_real_scans.py
      --refine-mesh $<TARGET_FILE:refine-mesh> --cgal-mesh-check $<TARGET_FILE:cgal-mesh-check>
      --out ${real_scans_dir})
  add_test(NAME RealScans.inputs COMMAND ${real_scans} --inputs-only)
  set_tests_properties(RealScans.inputs PROPERTIES FIXTURES_SETUP real_scan_inputs TIMEOUT 300)
  # Every case of the script (the decimated ch2 surfaces come out closed since their last holes
  # are filled after the protocol, and ch2's reaches 20 degrees since thin handles are cut).
  foreach(case frame_ch2 frame_skull frame_ch2_oblique skull_threshold skull_threshold_remesh
               ch2_threshold ch2_threshold_remesh ch2_oblique_threshold_remesh ch2_fe_q08
               ch2_fe_remesh ch2_fe30_q08 ch2_fe2000_q08 ch2_fe50_q08 ch2_oblique_fe_q08 skull_mc
               skull_mc_sinc skull_mc4_sinc skull_discrete_mc skull_skimage ch2bet_fe_q08
               inia19_fe_remesh)
    add_test(NAME RealScans.${case} COMMAND ${real_scans} --reuse-inputs --case ${case} --assert)
    # Each case's limit is 120 s (checked by the script); the timeout only stops a hang.
    set_tests_properties(RealScans.${case} PROPERTIES FIXTURES_REQUIRED real_scan_inputs
                         TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
  endforeach()
endif()
