# Compiles shaders with glslangValidator into headers holding their SPIR-V words, so the binary
# needs no shader files at run time. Rebuilds when any glsl/*.h or glsl/*.glsl changes.

# One shader `src` into header `out` as the array spirv_<var>, with the extra glslang arguments
# that follow (preprocessor definitions).
function(slicecast_compile_shader src var out)
  file(GLOB SHADER_INCLUDES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/glsl/*.h ${CMAKE_SOURCE_DIR}/glsl/*.glsl)
  set(debug_flag "")
  if(SLICECAST_SHADER_DEBUG)
    set(debug_flag "-g")
  endif()
  # The module is checked by spirv-val first: glslang can emit invalid SPIR-V (a specialisation-
  # constant expression that names itself, from a `const bool` computed from specialisation
  # constants), which a driver then refuses at pipeline creation without saying why.
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/shaders
    COMMAND ${GLSLANG} --target-env vulkan1.1 ${debug_flag} ${ARGN} -I${CMAKE_SOURCE_DIR}/glsl
            -o ${out}.spv ${CMAKE_SOURCE_DIR}/${src}
    COMMAND ${SPIRV_VAL} --target-env vulkan1.1 ${out}.spv
    COMMAND ${GLSLANG} --target-env vulkan1.1 ${debug_flag} ${ARGN} -I${CMAKE_SOURCE_DIR}/glsl
            --vn spirv_${var} -o ${out} ${CMAKE_SOURCE_DIR}/${src}
    DEPENDS ${CMAKE_SOURCE_DIR}/${src} ${SHADER_INCLUDES}
    COMMENT "glslang ${src} as ${var}")
endfunction()

# Each shader as shaders/<file name>.h, spirv_<file name with _ for .>, appended to OUT_VAR.
function(slicecast_shaders OUT_VAR)
  set(headers ${${OUT_VAR}})
  foreach(src ${ARGN})
    get_filename_component(name ${src} NAME)
    string(REPLACE "." "_" var ${name})
    set(out ${CMAKE_BINARY_DIR}/shaders/${name}.h)
    slicecast_compile_shader(${src} ${var} ${out})
    list(APPEND headers ${out})
  endforeach()
  set(${OUT_VAR} ${headers} PARENT_SCOPE)
endfunction()

# The same shader compiled again with preprocessor definitions (e.g. -DSC_VOLUME_IMAGE=r16), as
# shaders/<name>.h, spirv_<name>, appended to OUT_VAR: a variant whose SPIR-V declares a
# capability that not every device has, so that the plain module stays valid there.
function(slicecast_shader_variant OUT_VAR src name)
  set(out ${CMAKE_BINARY_DIR}/shaders/${name}.h)
  slicecast_compile_shader(${src} ${name} ${out} ${ARGN})
  set(${OUT_VAR} ${${OUT_VAR}} ${out} PARENT_SCOPE)
endfunction()
