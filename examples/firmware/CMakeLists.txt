# The firmware example: the trical library with only the on-device path (the ellipsoid start
# and gn), an example that calibrates a magnetometer and an accelerometer, and a budget
# program that measures one magnetometer calibration. run-qemu.sh drives it:
#
#   device: cmake -S examples/firmware -B build/fw-m4f -DCMAKE_BUILD_TYPE=MinSizeRel \
#             -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake -DTRICAL_ARM_CPU=cortex-m4f \
#             -DTRICAL_REAL=float -DEXAMPLE_BOARD=mps2-an386
#   host:   cmake -S examples/firmware -B build/fw-host -DEXAMPLE_BOARD=host (double: the reference)
cmake_minimum_required(VERSION 3.20)  # the library's minimum (../../CMakeLists.txt)
project(trical_firmware LANGUAGES C)

set(EXAMPLE_BOARD "host" CACHE STRING "host, mps2-an386 (Cortex-M4F) or microbit (Cortex-M0)")
set(EXAMPLE_MAG_READINGS 300 CACHE STRING "Magnetometer readings of the example")

set(EXAMPLE_METHOD "gn" CACHE STRING "The method the example and budget programs use: gn (the on-device path), ellipsoid, ml, paper or quartic")
set_property(CACHE EXAMPLE_METHOD PROPERTY STRINGS gn ellipsoid ml paper quartic)
string(TOUPPER "${EXAMPLE_METHOD}" example_method)
if(NOT example_method MATCHES "^(GN|ELLIPSOID|ML|PAPER|QUARTIC)$")
  message(FATAL_ERROR "EXAMPLE_METHOD must be gn, ellipsoid, ml, paper or quartic, not '${EXAMPLE_METHOD}'")
endif()

# The library, as firmware links it: only the solver of that method.
set(TRICAL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(TRICAL_DISPATCH OFF CACHE BOOL "" FORCE)
foreach(method PAPER QUARTIC ELLIPSOID GN ML)
  if(method STREQUAL example_method)
    set(TRICAL_WITH_${method} ON CACHE BOOL "" FORCE)
  else()
    set(TRICAL_WITH_${method} OFF CACHE BOOL "" FORCE)
  endif()
endforeach()
# No robust estimation on the device; the accelerometer's motion measure where the example
# calibrates an accelerometer (run-qemu.sh builds the magnetometer's budget programs without it:
# a magnetometer firmware does not link it).
set(EXAMPLE_MOTION ON CACHE BOOL "Link the accelerometer's motion measure (TRICAL_WITH_MOTION)")
set(EXAMPLE_SMALL_STACK OFF CACHE BOOL "The micro:bit's budget programs: a 2.5 KB stack, room for 1000 readings")
set(TRICAL_WITH_ROBUST OFF CACHE BOOL "" FORCE)
set(TRICAL_WITH_MOTION ${EXAMPLE_MOTION} CACHE BOOL "" FORCE)
# The parts of the library left out (src/config.h, docs/c-and-firmware.md "Compile-time options"):
# run-qemu.sh's budget programs, the judged build, leave out UPPER_TRIANGULAR SMALL_MODELS CLIPPING
# SETTINGS_CHECK TRACE HEADING; the host reference and the example keep every part.
set(EXAMPLE_LEAVE_OUT "" CACHE STRING "Parts of the library to leave out: TRICAL_WITH_<part> OFF for each")
foreach(part UPPER_TRIANGULAR SMALL_MODELS CLIPPING SETTINGS_CHECK TRACE HEADING)
  if(part IN_LIST EXAMPLE_LEAVE_OUT)
    set(TRICAL_WITH_${part} OFF CACHE BOOL "" FORCE)
  else()
    set(TRICAL_WITH_${part} ON CACHE BOOL "" FORCE)
  endif()
endforeach()
foreach(part IN LISTS EXAMPLE_LEAVE_OUT)
  if(NOT part MATCHES "^(UPPER_TRIANGULAR|SMALL_MODELS|CLIPPING|SETTINGS_CHECK|TRACE|HEADING)$")
    message(FATAL_ERROR "EXAMPLE_LEAVE_OUT: '${part}' is not a part the library may leave out")
  endif()
endforeach()
get_filename_component(TRICAL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
add_subdirectory(${TRICAL_ROOT} trical)

set(EXAMPLE_WARNINGS -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)
target_compile_options(trical PRIVATE -Wdouble-promotion)

if(EXAMPLE_BOARD STREQUAL "host")
  set(board_source board_host.c)
  set(board_budgets "100;300;1000")
elseif(EXAMPLE_BOARD STREQUAL "mps2-an386")
  set(board_source board_cortexm.c)
  set(board_define BOARD_MPS2_AN386)
  # QEMU's AN386: 4 MB of code SRAM at 0, 4 MB of data SRAM at 0x20000000.
  set(BOARD_FLASH_ORIGIN 0x00000000)
  set(BOARD_FLASH_SIZE 4M)
  set(BOARD_RAM_ORIGIN 0x20000000)
  set(BOARD_RAM_SIZE 4M)
  set(BOARD_STACK_SIZE 0x4000)
  set(board_budgets "100;300;1000")
elseif(EXAMPLE_BOARD STREQUAL "microbit")
  set(board_source board_cortexm.c)
  set(board_define BOARD_MICROBIT)
  # nRF51822: 256 KB flash, 16 KB RAM.
  set(BOARD_FLASH_ORIGIN 0x00000000)
  set(BOARD_FLASH_SIZE 256K)
  set(BOARD_RAM_ORIGIN 0x20000000)
  set(BOARD_RAM_SIZE 16K)
  # 6 KB of stack for the example (the path with the verdict needs 1.5 KB, the example's printing
  # more); the budget programs print little, and with 2.5 KB (EXAMPLE_SMALL_STACK, run-qemu.sh's
  # budget build) their buffer of 1000 readings (12 KB) fits beside it.
  if(EXAMPLE_SMALL_STACK)
    set(BOARD_STACK_SIZE 0xA00)
    set(board_budgets "100;300;1000")
  else()
    set(BOARD_STACK_SIZE 0x1800)
    set(board_budgets "100;300")
  endif()
else()
  message(FATAL_ERROR "EXAMPLE_BOARD must be host, mps2-an386 or microbit, not '${EXAMPLE_BOARD}'")
endif()
# The reading counts of the budget programs: the board's unless given (-DEXAMPLE_BUDGET_READINGS=100).
if(NOT EXAMPLE_BUDGET_READINGS)
  set(EXAMPLE_BUDGET_READINGS "${board_budgets}")
endif()
if(NOT EXAMPLE_BOARD STREQUAL "host")
  configure_file(cortexm.ld.in ${CMAKE_CURRENT_BINARY_DIR}/board.ld @ONLY)
endif()

set(MAG_CSV ${TRICAL_ROOT}/examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv)
set(ACCEL_CSV ${TRICAL_ROOT}/examples/data/suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv)

# One firmware image: NAME from SOURCE with MAG_COUNT magnetometer readings.
function(example_image name source mag_count)
  set(readings ${CMAKE_CURRENT_BINARY_DIR}/readings_${mag_count}.c)
  if(NOT TARGET readings_${mag_count})
    add_custom_command(OUTPUT ${readings}
      COMMAND ${CMAKE_COMMAND} -DMAG_CSV=${MAG_CSV} -DACCEL_CSV=${ACCEL_CSV} -DMAG_COUNT=${mag_count}
              -DOUT=${readings} -P ${CMAKE_CURRENT_SOURCE_DIR}/readings.cmake
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/readings.cmake ${MAG_CSV} ${ACCEL_CSV} VERBATIM)
    add_custom_target(readings_${mag_count} DEPENDS ${readings})
  endif()
  set(calibrate_source calibrate_readings.c)
  if(source STREQUAL "fit_unjudged.c")
    set(calibrate_source "") # the fit alone: nothing of trical_calibrate() linked
  endif()
  add_executable(${name} ${source} ${calibrate_source} console.c ${board_source} ${readings})
  add_dependencies(${name} readings_${mag_count})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE trical)
  target_compile_options(${name} PRIVATE ${EXAMPLE_WARNINGS})
  # Reals of workspace (trical_workspace_size): paper and quartic 4 (12 + 3 N), ml 6 N, others none.
  if(example_method MATCHES "^(PAPER|QUARTIC)$")
    math(EXPR workspace "4 * (12 + 3 * ${mag_count})")
  elseif(example_method STREQUAL "ML")
    math(EXPR workspace "6 * ${mag_count}")
  else()
    set(workspace 1)
  endif()
  target_compile_definitions(${name} PRIVATE EXAMPLE_CAPACITY=${mag_count} EXAMPLE_METHOD=TRICAL_METHOD_${example_method}
                             EXAMPLE_WORKSPACE_REALS=${workspace})
  if(board_define)
    target_compile_definitions(${name} PRIVATE ${board_define})
    target_link_options(${name} PRIVATE -nostartfiles -T${CMAKE_CURRENT_BINARY_DIR}/board.ld
                        -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
    target_link_libraries(${name} PRIVATE m)
    set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/board.ld)
  endif()
endfunction()

example_image(trical_example main.c ${EXAMPLE_MAG_READINGS})
foreach(n IN LISTS EXAMPLE_BUDGET_READINGS)
  example_image(trical_budget_${n} budget.c ${n})
endforeach()
if(300 IN_LIST EXAMPLE_BUDGET_READINGS)
  example_image(trical_fit_unjudged_300 fit_unjudged.c 300)
endif()
