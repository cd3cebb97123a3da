# vtolgen runtime for flight stacks: the generated controller (generated/) and the controller
# object around it (runtime/), as one static library. From a flight stack:
#
#   set(VTOLGEN_FLOAT ON CACHE BOOL "")        # single precision (Cortex-M4F/M7 class FPU)
#   add_subdirectory(path/to/vtolgen)
#   target_link_libraries(my_module PRIVATE vtolgen::runtime)
#   #include "vtolgen_runtime.h"                 (and "vtolgen_frames.h" for ENU/FLU,
#                                                "vtolgen_units.h" for the length unit)
#
# VTOLGEN_FLOAT is a PUBLIC compile definition, so every file that includes the headers sees
# the same vtolgen_real as the library. The sources are C99 with no dynamic memory and no global
# mutable state; VTOLGEN_STRICT turns on the strict warning set of docs/design.md as errors
# (mk/flags.mk).
cmake_minimum_required(VERSION 3.13)
project(vtolgen_runtime VERSION 0.1.0 LANGUAGES C)

option(VTOLGEN_FLOAT "Build the controller in single precision (float)" OFF)
option(VTOLGEN_STRICT "Warnings of docs/design.md as errors (gcc/clang)" ON)
option(VTOLGEN_BUILD_EXAMPLES "Build runtime/examples (the closed-loop demo)" OFF)

file(GLOB VTOLGEN_GENERATED_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generated/*.c)
add_library(vtolgen_runtime STATIC
  ${VTOLGEN_GENERATED_SOURCES}
  runtime/vtolgen_runtime.c
  runtime/vtolgen_frames.c
  runtime/vtolgen_refgen.c
  runtime/vtolgen_units.c)
add_library(vtolgen::runtime ALIAS vtolgen_runtime)
target_include_directories(vtolgen_runtime PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/generated
  ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
set_target_properties(vtolgen_runtime PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(VTOLGEN_FLOAT)
  target_compile_definitions(vtolgen_runtime PUBLIC VTOLGEN_FLOAT)
endif()
if(VTOLGEN_STRICT AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  # the strict flags, from their one definition (mk/flags.mk, also read by Make and Python)
  file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/mk/flags.mk VTOLGEN_STRICT_LINE
       REGEX "^VTOLGEN_STRICT_FLAGS :=")
  string(REGEX REPLACE "^VTOLGEN_STRICT_FLAGS :=[ ]*" "" VTOLGEN_STRICT_FLAGS "${VTOLGEN_STRICT_LINE}")
  separate_arguments(VTOLGEN_STRICT_FLAGS UNIX_COMMAND "${VTOLGEN_STRICT_FLAGS}")
  if(NOT VTOLGEN_STRICT_FLAGS)
    message(FATAL_ERROR "vtolgen: no VTOLGEN_STRICT_FLAGS line in mk/flags.mk")
  endif()
  target_compile_options(vtolgen_runtime PRIVATE ${VTOLGEN_STRICT_FLAGS})
endif()
find_library(VTOLGEN_LIBM m)
if(VTOLGEN_LIBM)
  target_link_libraries(vtolgen_runtime PUBLIC ${VTOLGEN_LIBM})
endif()

if(VTOLGEN_BUILD_EXAMPLES)
  # the demo's parameters come from a config, as a C initializer written by
  # `vtolgen export --config configs/default.toml --out DIR/vtolgen_demo_params.h --function vtolgen_demo_params --plant`
  # (make runtime-demo writes build/runtime/vtolgen_demo_params.h)
  set(VTOLGEN_EXAMPLE_PARAMS_DIR "" CACHE PATH "folder of vtolgen_demo_params.h (the demo's parameters)")
  if(NOT EXISTS "${VTOLGEN_EXAMPLE_PARAMS_DIR}/vtolgen_demo_params.h")
    message(FATAL_ERROR "vtolgen: VTOLGEN_BUILD_EXAMPLES needs VTOLGEN_EXAMPLE_PARAMS_DIR with "
            "vtolgen_demo_params.h: run `make build/runtime/vtolgen_demo_params.h` or "
            "`vtolgen export --config configs/default.toml --out DIR/vtolgen_demo_params.h --function vtolgen_demo_params --plant`")
  endif()
  add_executable(vtolgen_closed_loop_demo runtime/examples/closed_loop_demo.c)
  target_include_directories(vtolgen_closed_loop_demo PRIVATE ${VTOLGEN_EXAMPLE_PARAMS_DIR})
  target_link_libraries(vtolgen_closed_loop_demo PRIVATE vtolgen::runtime)
  set_target_properties(vtolgen_closed_loop_demo PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
endif()
