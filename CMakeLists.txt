cmake_minimum_required(VERSION 3.22)
project(slicecast LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(SLICECAST_SHADER_DEBUG "Compile shaders with debug info (-g)" OFF)
option(SLICECAST_WERROR "Treat compiler warnings as errors (CI builds)" OFF)
option(SLICECAST_FUZZ "Build only the CPU library and the libFuzzer targets fuzz_<parser> (clang; tools/fuzz)" OFF)
set(SLICECAST_SANITIZE "" CACHE STRING "Sanitizers to build with, as -fsanitize takes them (e.g. address,undefined)")
# The Python module (python/, docs/PYTHON.md). Off in sanitizer and fuzz builds: a sanitized
# extension needs the sanitizer runtime preloaded into the interpreter.
option(SLICECAST_PYTHON "Build the Python module slicecast (pybind11)" ON)
if(SLICECAST_SANITIZE OR SLICECAST_FUZZ)
  set(SLICECAST_PYTHON OFF)
endif()
if(SLICECAST_PYTHON)
  # The static libraries go into the module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  # Debian's interpreter, where tools/setup.sh installs numpy, pytest and pybind11 (a pyenv or
  # virtual environment first on PATH may lack them); pip install . names its own.
  if(NOT DEFINED Python3_EXECUTABLE AND NOT DEFINED SKBUILD AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
endif()

find_package(Vulkan REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
# Debian's OpenImageIOConfig.cmake names /usr/include/opencv4, absent without libopencv-dev;
# its pkg-config file does not.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(ZLIB REQUIRED)
# DCMTK reads DICOM (cpu/formats/dicom.cpp): docs/FORMATS.md, "DICOM", says why it and not GDCM.
find_package(DCMTK CONFIG REQUIRED)
find_package(Threads REQUIRED)
if(NOT DEFINED SKBUILD)
  find_package(GTest REQUIRED)
endif()
find_program(GLSLANG glslangValidator REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)  # Debian's spirv-tools, which glslang-tools depends on

add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
if(SLICECAST_WERROR)
  add_compile_options(-Werror)
endif()
if(SLICECAST_SANITIZE)
  # Frame pointers and no recovery: a report names its stack and fails the test that caused it.
  add_compile_options(-fsanitize=${SLICECAST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SLICECAST_SANITIZE})
endif()
if(SLICECAST_FUZZ)
  # Coverage instrumentation for libFuzzer in everything the parsers run.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
add_compile_definitions(GLM_FORCE_DEPTH_ZERO_TO_ONE)

# cpu/: everything that needs no Vulkan.
file(GLOB_RECURSE CPU_SOURCES CONFIGURE_DEPENDS cpu/*.cpp)
add_library(slicecast_cpu STATIC ${CPU_SOURCES})
target_include_directories(slicecast_cpu PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(slicecast_cpu PUBLIC glm::glm nlohmann_json::nlohmann_json
  PkgConfig::OIIO ZLIB::ZLIB Threads::Threads DCMTK::dcmdata DCMTK::dcmjpeg DCMTK::dcmjpls)

# tests/fuzz/: one libFuzzer target per parser, all through the harness the test suite also runs.
if(SLICECAST_FUZZ)
  add_library(slicecast_fuzz_harness STATIC tests/fuzz/harness.cpp)
  target_link_libraries(slicecast_fuzz_harness PUBLIC slicecast_cpu)
  # One target per seed corpus (tests/fuzz/corpus/<target>/; Fuzz.EveryCorpusInputIsRefusedOrRead
  # checks that every harness target keeps one).
  file(GLOB FUZZ_CORPORA LIST_DIRECTORIES true RELATIVE ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/*)
  foreach(target ${FUZZ_CORPORA})
    add_executable(fuzz_${target} tests/fuzz/entry.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE SLICECAST_FUZZ_TARGET="${target}")
    target_link_libraries(fuzz_${target} PRIVATE slicecast_fuzz_harness)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  return()
endif()

# glsl/: shaders compiled to SPIR-V at build time and embedded as uint32_t arrays.
include(cmake/shaders.cmake)
slicecast_shaders(SHADER_HEADERS glsl/raycast.comp glsl/slice.vert glsl/slice_clip.vert glsl/slice.frag glsl/slice_mip.frag glsl/slice_range.comp glsl/similarity.comp)
# raycast.comp reading the scalar volume and the transfer table as storage images (the volume's
# of its format, 16-bit, float, or an 8-bit volume's RG8 pairs) and filtering them itself
# (glsl/volume_image.glsl), and each with the occupancy lookups in rounds per subgroup
# (SC_SKIP_ROUNDS, subgroup ballots; renderer/raycast_gpu.cpp).
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_r16_comp -DSC_VOLUME_IMAGE=r16)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_r32f_comp -DSC_VOLUME_IMAGE=r32f)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_rounds_comp -DSC_SKIP_ROUNDS)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_r16_rounds_comp -DSC_VOLUME_IMAGE=r16 -DSC_SKIP_ROUNDS)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_r32f_rounds_comp -DSC_VOLUME_IMAGE=r32f -DSC_SKIP_ROUNDS)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_rg8_comp -DSC_VOLUME_IMAGE=rg8 -DSC_VOLUME_PAIRS)
slicecast_shader_variant(SHADER_HEADERS glsl/raycast.comp raycast_rg8_rounds_comp -DSC_VOLUME_IMAGE=rg8 -DSC_VOLUME_PAIRS -DSC_SKIP_ROUNDS)

# renderer/: Vulkan.
file(GLOB RENDERER_SOURCES CONFIGURE_DEPENDS renderer/*.cpp)
add_library(slicecast_renderer STATIC ${RENDERER_SOURCES} ${SHADER_HEADERS})
target_include_directories(slicecast_renderer PUBLIC ${CMAKE_BINARY_DIR}/shaders)
# NLopt (Debian's libnlopt-dev): the registration's optimiser (renderer/register.h).
find_package(NLopt CONFIG REQUIRED)
target_link_libraries(slicecast_renderer PUBLIC slicecast_cpu Vulkan::Vulkan NLopt::nlopt)

# tools/: the command-line entry point.
file(GLOB_RECURSE TOOL_SOURCES CONFIGURE_DEPENDS tools/cli/*.cpp tools/runs/*.cpp)
add_executable(slicecast ${TOOL_SOURCES})
target_link_libraries(slicecast PRIVATE slicecast_renderer)
# MPI (Debian's OpenMPI, installed by tools/setup.sh): frame sequences over the ranks of an mpirun
# job (tools/runs/ranks.h). Without it slicecast builds, and refuses a launch of several ranks.
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  target_compile_definitions(slicecast PRIVATE SLICECAST_MPI)
  target_link_libraries(slicecast PRIVATE MPI::MPI_CXX)
endif()

# python/: the module `slicecast`, into build/python/ (tests put it on PYTHONPATH); pip install .
# (pyproject.toml, scikit-build-core) builds and installs only this target.
if(SLICECAST_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(slicecast_python MODULE python/module.cpp)
  target_link_libraries(slicecast_python PRIVATE slicecast_renderer)
  set_target_properties(slicecast_python PROPERTIES OUTPUT_NAME slicecast LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  install(TARGETS slicecast_python LIBRARY DESTINATION . COMPONENT python)
endif()

if(NOT DEFINED SKBUILD)
  enable_testing()
  add_subdirectory(tests)
endif()
