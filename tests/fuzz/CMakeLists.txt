# libFuzzer targets (REFINE_FUZZ=ON, clang; the `fuzz` preset): the header checks of the three
# volume formats and the five mesh parsers. tests/fuzz/run.sh seeds and runs them.
set(fuzz_volume_kinds nrrd nifti metaimage)
set(ext_nrrd .nrrd)
set(ext_nifti .nii)
set(ext_metaimage .mha)
set(fuzz_mesh_kinds off obj ply stl vtk vtp)
# Only the readers, built again with the fuzzer's instrumentation (clang 14 crashes on the
# sampler's `omp simd` loops under the sanitizers, and nothing else is needed).
set(src ${PROJECT_SOURCE_DIR}/src/refine)
add_library(refine_fuzz_readers STATIC
  ${src}/core/log.cpp ${src}/core/input_file.cpp
  ${src}/volume/header_check.cpp ${src}/volume/header_check_common.cpp
  ${src}/volume/header_check_nrrd.cpp ${src}/volume/header_check_nifti.cpp
  ${src}/volume/header_check_metaimage.cpp ${src}/volume/nrrd_ascii.cpp
  ${src}/mesh/mesh_read.cpp ${src}/mesh/mesh_read_ply.cpp ${src}/mesh/mesh_read_vtk.cpp
  ${src}/mesh/mesh_read_vtp.cpp ${src}/mesh/vtk_xml_document.cpp ${src}/mesh/vtk_xml_payload.cpp
  ${src}/mesh/mesh_space.cpp)
target_include_directories(refine_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(refine_fuzz_readers PUBLIC spdlog::spdlog ZLIB::ZLIB)
add_custom_target(fuzz)
foreach(kind IN LISTS fuzz_volume_kinds fuzz_mesh_kinds)
  add_executable(fuzz_${kind} fuzz_reader.cpp)
  if(kind IN_LIST fuzz_volume_kinds)
    target_compile_definitions(fuzz_${kind} PRIVATE FUZZ_VOLUME FUZZ_EXTENSION="${ext_${kind}}")
  else()
    target_compile_definitions(fuzz_${kind} PRIVATE FUZZ_EXTENSION=".${kind}")
  endif()
  target_link_libraries(fuzz_${kind} PRIVATE refine_fuzz_readers)
  target_link_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(fuzz fuzz_${kind})
endforeach()
