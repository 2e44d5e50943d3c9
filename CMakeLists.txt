cmake_minimum_required(VERSION 3.20)
# ITK's HDF5 probe needs the C language enabled as well.
project(refine-mesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(REFINE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(REFINE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(REFINE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(PNG REQUIRED)
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIONIFTI
             ITKIOMeta ITKIOGDCM ITKImageIntensity ITKImageGradient)

if(REFINE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(REFINE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
endif()

set(REFINE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow)

# The core library: no ITK headers anywhere in it, so it and the tests compile fast.
add_library(refine_core
  src/refine/core/log.cpp
  src/refine/core/warning_capture.cpp
  src/refine/core/parallel.cpp
  src/refine/core/cpu_quota.cpp
  src/refine/core/atomic_file.cpp
  src/refine/core/sha256.cpp
  src/refine/core/input_file.cpp
  src/refine/volume/volume.cpp
  src/refine/volume/header_check.cpp
  src/refine/volume/header_check_common.cpp
  src/refine/volume/header_check_nrrd.cpp
  src/refine/volume/header_check_nifti.cpp
  src/refine/volume/header_check_metaimage.cpp
  src/refine/volume/nrrd_ascii.cpp
  src/refine/volume/gaussian_sampler.cpp
  src/refine/volume/noise_estimate.cpp
  src/refine/mesh/mesh.cpp
  src/refine/mesh/half_edge_build.cpp
  src/refine/mesh/mesh_topology.cpp
  src/refine/mesh/mesh_read.cpp
  src/refine/mesh/mesh_read_ply.cpp
  src/refine/mesh/mesh_read_vtk.cpp
  src/refine/mesh/mesh_read_vtp.cpp
  src/refine/mesh/vtk_xml_document.cpp
  src/refine/mesh/vtk_xml_payload.cpp
  src/refine/mesh/mesh_write.cpp
  src/refine/mesh/mesh_write_vtk.cpp
  src/refine/mesh/mesh_space.cpp
  src/refine/mesh/mesh_checks.cpp
  src/refine/mesh/crossing_change.cpp
  src/refine/mesh/crossing_guard.cpp
  src/refine/mesh/surface_grid.cpp
  src/refine/mesh/cell_raster.cpp
  src/refine/mesh/hub_directions.cpp
  src/refine/mesh/triangle_index.cpp
  src/refine/mesh/mesh_repair.cpp
  src/refine/mesh/boundary_loops.cpp
  src/refine/mesh/hole_filling.cpp
  src/refine/mesh/hole_zipping.cpp
  src/refine/mesh/hole_patch.cpp
  src/refine/mesh/hole_widening.cpp
  src/refine/mesh/scan_cap.cpp
  src/refine/mesh/untangle.cpp
  src/refine/mesh/crossing_excision.cpp
  src/refine/mesh/disk_excision.cpp
  src/refine/mesh/mesh_orientation.cpp
  src/refine/mesh/winding_index.cpp
  src/refine/mesh/topology.cpp
  src/refine/mesh/isosurface.cpp
  src/refine/mask/inside_mask.cpp
  src/refine/mask/mask_components.cpp
  src/refine/mask/mask_topology.cpp
  src/refine/mask/distance_transform.cpp
  src/refine/mask/morphology.cpp
  src/refine/mask/topology_control.cpp
  src/refine/ops/edge_detector.cpp
  src/refine/ops/edge_localisation.cpp
  src/refine/ops/inaccuracy_cache.cpp
  src/refine/ops/edge_dislocation.cpp
  src/refine/ops/curved_edge_profile.cpp
  src/refine/ops/blurred_mesh_model.cpp
  src/refine/ops/edge_detector_shape.cpp
  src/refine/ops/edge_detector_bias.cpp
  src/refine/ops/edge_detector_blur.cpp
  src/refine/ops/edge_detector_retry.cpp
  src/refine/ops/point_spread.cpp
  src/refine/ops/blur_estimator.cpp
  src/refine/ops/wall_fit.cpp
  src/refine/ops/wall_probe.cpp
  src/refine/ops/edge_swap.cpp
  src/refine/ops/smoothing.cpp
  src/refine/ops/remesh.cpp
  src/refine/ops/edge_collapse.cpp
  src/refine/ops/handle_cut.cpp
  src/refine/ops/angle_repair.cpp
  src/refine/quality/quality.cpp
  src/refine/protocol/protocol.cpp
  src/refine/protocol/step_runner.cpp
  src/refine/protocol/mesh_from_scan.cpp
  src/refine/protocol/report.cpp
  src/refine/qc/png.cpp
  src/refine/qc/html.cpp
  src/refine/qc/histogram.cpp
  src/refine/qc/colour_map.cpp
  src/refine/qc/slice_view.cpp
  src/refine/qc/surface_render.cpp
  src/refine/qc/edge_fit.cpp
  src/refine/qc/qc_summary.cpp
  src/refine/qc/qc_page.cpp
  src/refine/qc/batch_index.cpp
  src/refine/phantom/phantom.cpp
  src/refine/phantom/anisotropic_scenes.cpp
  src/refine/phantom/mesh_spoiling.cpp
  src/refine/phantom/torus.cpp
  src/refine/phantom/shell.cpp
)
target_include_directories(refine_core PUBLIC src)
target_compile_options(refine_core PRIVATE ${REFINE_WARNINGS})
target_compile_definitions(refine_core PUBLIC REFINE_VERSION="${PROJECT_VERSION}"
                                        PRIVATE _USE_MATH_DEFINES)
# OpenMesh is public: refine::Mesh is its half-edge mesh (src/refine/mesh/mesh.h).
target_link_libraries(refine_core PUBLIC spdlog::spdlog Threads::Threads nlohmann_json::nlohmann_json
                                         OpenMeshCore PRIVATE ZLIB::ZLIB PNG::PNG)
target_include_directories(refine_core SYSTEM PUBLIC ${OPENMESH_INCLUDE_DIRS})

# The only translation units that include ITK: reading and writing volumes.
add_library(refine_itkio src/refine/volume/volume_io_itk.cpp src/refine/volume/volume_write_itk.cpp
                        src/refine/volume/dicom_slice_screen.cpp
                        src/refine/volume/dicom_series_check.cpp)
# GDCM (a dependency of Debian's ITK) for silencing its warnings and checking slice files.
find_path(GDCM_INCLUDE_DIR gdcmTrace.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
find_library(GDCM_COMMON_LIBRARY gdcmCommon REQUIRED)
find_library(GDCM_DSED_LIBRARY gdcmDSED REQUIRED)
find_library(GDCM_MSFF_LIBRARY gdcmMSFF REQUIRED)
target_include_directories(refine_itkio SYSTEM PRIVATE ${ITK_INCLUDE_DIRS} ${GDCM_INCLUDE_DIR})
target_compile_options(refine_itkio PRIVATE ${REFINE_WARNINGS})
target_link_libraries(refine_itkio PUBLIC refine_core PRIVATE ${ITK_LIBRARIES} ${GDCM_COMMON_LIBRARY}
                                          ${GDCM_DSED_LIBRARY} ${GDCM_MSFF_LIBRARY})

add_executable(refine-mesh apps/refine-mesh/main.cpp apps/refine-mesh/run_config.cpp
                           apps/refine-mesh/options.cpp apps/refine-mesh/option_table.cpp
                           apps/refine-mesh/input_mesh.cpp apps/refine-mesh/crossings_left.cpp
                           apps/refine-mesh/second_run.cpp apps/refine-mesh/holes_left.cpp
                           apps/refine-mesh/progress.cpp
                           apps/refine-mesh/slicer_xml.cpp apps/refine-mesh/qc_index_command.cpp
                           apps/refine-mesh/man_page.cpp apps/refine-mesh/run_report.cpp
                           apps/refine-mesh/output_arrays.cpp)
target_compile_options(refine-mesh PRIVATE ${REFINE_WARNINGS})
target_link_libraries(refine-mesh PRIVATE refine_itkio CLI11::CLI11)
# The man page is printed by the tool from its option table, so it cannot disagree with --help.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/refine-mesh.1
                   COMMAND refine-mesh --man > ${CMAKE_CURRENT_BINARY_DIR}/refine-mesh.1
                   DEPENDS refine-mesh)
add_custom_target(refine-mesh-man ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/refine-mesh.1)

add_executable(make-phantom apps/make-phantom/main.cpp)
target_compile_options(make-phantom PRIVATE ${REFINE_WARNINGS})
target_link_libraries(make-phantom PRIVATE refine_itkio CLI11::CLI11)

# ED accuracy on analytic phantoms (the figures of the README and issue 12); no ITK.
add_executable(refine-accuracy apps/accuracy/main.cpp)
target_compile_options(refine-accuracy PRIVATE ${REFINE_WARNINGS})
target_link_libraries(refine-accuracy PRIVATE refine_core CLI11::CLI11)

# The benchmark; its ITK filter lives in one file of its own.
add_library(refine_bench_itk STATIC apps/bench/itk_gradient_pass.cpp)
target_include_directories(refine_bench_itk SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(refine_bench_itk PRIVATE ${ITK_LIBRARIES})
add_executable(refine-bench apps/bench/main.cpp apps/bench/ct_scene.cpp apps/bench/sampler_bench.cpp
                            apps/bench/child_process.cpp apps/bench/fan_pole.cpp)
target_compile_options(refine-bench PRIVATE ${REFINE_WARNINGS})
target_link_libraries(refine-bench PRIVATE refine_itkio refine_bench_itk CLI11::CLI11)
add_dependencies(refine-bench refine-mesh)

if(REFINE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(REFINE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Installing and packaging: the two tools, the man page, and a .deb that declares the Debian
# libraries it links (found by dpkg-shlibdeps).
include(GNUInstallDirs)
install(TARGETS refine-mesh make-phantom RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/refine-mesh.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES src/refine/protocol/report.schema.json
        DESTINATION ${CMAKE_INSTALL_DATADIR}/refine-mesh)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME refine-mesh)
set(CPACK_PACKAGE_CONTACT "refine-mesh developers <refine-mesh@example.org>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "accurate, high-quality triangle meshes from 3D grey-scale scans")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
