cmake_minimum_required(VERSION 3.20)  # ctest --test-dir
project(trical VERSION 0.1.0 LANGUAGES C)

# The version lives in project() above and in trical_types.h; refuse to build when they disagree.
foreach(part MAJOR MINOR PATCH)
  file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/trical_types.h line REGEX "#define TRICAL_VERSION_${part} ")
  string(REGEX REPLACE ".*TRICAL_VERSION_${part} +([0-9]+).*" "\\1" TRICAL_HEADER_${part} "${line}")
endforeach()
if(NOT "${TRICAL_HEADER_MAJOR}.${TRICAL_HEADER_MINOR}.${TRICAL_HEADER_PATCH}" STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "trical_types.h says version ${TRICAL_HEADER_MAJOR}.${TRICAL_HEADER_MINOR}."
                      "${TRICAL_HEADER_PATCH}, CMakeLists.txt says ${PROJECT_VERSION}")
endif()

# ---- options -----------------------------------------------------------------
set(TRICAL_REAL "double" CACHE STRING "Scalar type of the C core: double or float")
set_property(CACHE TRICAL_REAL PROPERTY STRINGS double float)
if(NOT TRICAL_REAL STREQUAL "double" AND NOT TRICAL_REAL STREQUAL "float")
  message(FATAL_ERROR "TRICAL_REAL must be 'double' or 'float', not '${TRICAL_REAL}'")
endif()
option(TRICAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TRICAL_BUILD_TESTS "Build the C tests" ON)
option(TRICAL_FUZZ "Build the libFuzzer harness tests/fuzz (clang)" OFF)
option(TRICAL_BUILD_PYTHON "Build the Python extension (set by pip / scikit-build-core)" OFF)
# Which solvers this build holds (src/solvers.c): firmware that needs only the on-device path
# (the ellipsoid start and gn) sets the others OFF, and their code is not linked.
foreach(method PAPER QUARTIC ELLIPSOID GN ML)
  option(TRICAL_WITH_${method} "Build the solver of this method into the library" ON)
endforeach()
# Optional parts of the pipeline (src/config.h): a firmware that does not use them
# sets them OFF and links neither their code nor the tests for them in every pass.
option(TRICAL_WITH_ROBUST "Robust estimation (settings.robust; src/weights.c)" ON)
option(TRICAL_WITH_MOTION "The accelerometer log's motion measure in trical_calibrate (reason motion; src/motion.c)" ON)
option(TRICAL_WITH_UPPER_TRIANGULAR "The upper-triangular canonical form (settings canonical = 1)" ON)
option(TRICAL_WITH_SMALL_MODELS "The diagonal and offset models (settings model; without them auto is the full model)" ON)
option(TRICAL_WITH_CLIPPING "The reason clipping (src/clipping.c)" ON)
option(TRICAL_WITH_SETTINGS_CHECK "trical_calibrate checks every setting's range and rule (without it: only what memory safety needs)" ON)
option(TRICAL_WITH_TRACE "The cost trace (trical_calibrate's trace argument)" ON)
option(TRICAL_WITH_HEADING "The magnetometer's expected heading error in trical_calibrate (result.heading, reason heading; src/heading.c)" ON)
option(TRICAL_DISPATCH "Compile the passes over the readings for AVX2 and AVX-512 too, picked at load time (where the compiler supports target_clones)" ON)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# No fused multiply-add contraction: trical_apply then gives the same bits as numpy's
# element-wise arithmetic. The core reads neither errno nor the floating-point exception
# flags, so sqrt need not set errno and a select may divide in the lane it discards: that
# lets the passes over the readings vectorise. Neither changes a result (IEEE rounding stays).
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set(TRICAL_WARNINGS -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion -ffp-contract=off
                      -fno-math-errno -fno-trapping-math)
endif()
if(TRICAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- the library ---------------------------------------------------------------
file(GLOB TRICAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
add_library(trical STATIC ${TRICAL_SOURCES})
target_include_directories(trical PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(trical PRIVATE ${TRICAL_WARNINGS})
# Position-independent for the Python extension; not on bare metal (Generic), where it would
# only add GOT loads.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set_target_properties(trical PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
# The solvers' options are the library's business (PRIVATE); the parts' are PUBLIC: what the
# library accepts (settings.robust, canonical, model) and reports (result.motion, clipping, heading) depends
# on them.
foreach(part PAPER QUARTIC ELLIPSOID GN ML ROBUST MOTION HEADING UPPER_TRIANGULAR SMALL_MODELS CLIPPING SETTINGS_CHECK TRACE)
  set(scope PRIVATE)
  if(NOT part MATCHES "^(PAPER|QUARTIC|ELLIPSOID|GN|ML)$")
    set(scope PUBLIC)
  endif()
  if(TRICAL_WITH_${part})
    target_compile_definitions(trical ${scope} TRICAL_WITH_${part}=1)
  else()
    target_compile_definitions(trical ${scope} TRICAL_WITH_${part}=0)
  endif()
endforeach()
if(TRICAL_REAL STREQUAL "float")
  target_compile_definitions(trical PUBLIC TRICAL_REAL=float) # TRICAL_USE_FLOAT follows (trical_types.h)
endif()
# The passes over the readings in three instruction sets, chosen when the library loads
# (GCC/Clang target_clones, via ifunc: x86-64 Linux). The lanes are explicit and nothing is
# contracted, so every variant returns the same bits; tests/run.sh compares them.
if(TRICAL_DISPATCH)
  include(CheckCSourceCompiles)
  check_c_source_compiles([=[
    __attribute__((target_clones("avx512f", "avx2", "default"))) static int twice(int x) { return 2 * x; }
    int main(void) { return twice(0); }
  ]=] TRICAL_HAVE_TARGET_CLONES)
  if(TRICAL_HAVE_TARGET_CLONES)
    target_compile_definitions(trical PRIVATE TRICAL_HAVE_TARGET_CLONES=1)
  endif()
endif()
find_library(TRICAL_LIBM m)
if(TRICAL_LIBM)
  target_link_libraries(trical PUBLIC ${TRICAL_LIBM})
endif()

# ---- C tests -------------------------------------------------------------------
if(TRICAL_BUILD_TESTS AND NOT TRICAL_BUILD_PYTHON)
  enable_testing()
  add_subdirectory(tests/c)
  add_subdirectory(tests/fuzz)
endif()

# ---- Python extension (pip install .) --------------------------------------------
if(TRICAL_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  # The binding: one C file per wrapped concern (python/binding/*.c), one extension module.
  file(GLOB TRICAL_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/binding/*.c)
  Python_add_library(_trical MODULE WITH_SOABI ${TRICAL_BINDING_SOURCES})
  target_link_libraries(_trical PRIVATE trical)
  target_include_directories(_trical PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/python/binding)
  target_compile_options(_trical PRIVATE ${TRICAL_WARNINGS})
  install(TARGETS _trical DESTINATION trical)
endif()

# ---- the C example (built with the tests, run by them on a bundled recording) -------
if(TRICAL_BUILD_TESTS AND NOT TRICAL_BUILD_PYTHON)
  add_executable(calibrate_stdin examples/c/calibrate_stdin.c)
  target_link_libraries(calibrate_stdin PRIVATE trical)
  target_compile_options(calibrate_stdin PRIVATE ${TRICAL_WARNINGS})
endif()
if(TRICAL_BUILD_TESTS AND NOT TRICAL_BUILD_PYTHON AND TRICAL_REAL STREQUAL "double")
  add_test(NAME example_calibrate_stdin
           COMMAND sh -c "$<TARGET_FILE:calibrate_stdin> mag < '${CMAKE_CURRENT_SOURCE_DIR}/examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv'")
  set_tests_properties(example_calibrate_stdin PROPERTIES
                       PASS_REGULAR_EXPRESSION "22745 readings, [0-9]+ iterations, converged")
endif()
