# CMake toolchain file for bare-metal Arm Cortex-M with the GNU Arm Embedded toolchain
# (arm-none-eabi-gcc, newlib). Reusable by any firmware project:
#
#   cmake -S . -B build-m4f -DCMAKE_TOOLCHAIN_FILE=<trical>/cmake/arm-none-eabi.cmake \
#         -DTRICAL_ARM_CPU=cortex-m4f -DTRICAL_REAL=float
#
# TRICAL_ARM_CPU picks the core and its floating-point ABI:
#   cortex-m4f      -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard (single-precision FPU)
#   cortex-m7f      -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard   (double-precision FPU)
#   cortex-m3       -mcpu=cortex-m3 -mfloat-abi=soft
#   cortex-m0plus   -mcpu=cortex-m0plus -mfloat-abi=soft (also runs on a Cortex-M0)
#
# The flags every translation unit of trical needs (the library's CMakeLists.txt sets them on
# its own target too; they are here for code that compiles trical's sources itself):
#   -ffp-contract=off   no fused multiply-add contraction: a float build gives the same bits
#                       whichever core or optimisation level, and the same as the host's float build
#   -fno-math-errno     sqrtf needs not set errno: it compiles to one vsqrt.f32 on an FPU, and
#                       libm's errno wrappers are not linked
#   -fno-trapping-math  the core reads no floating-point exception flags: lets the compiler keep
#                       branch-free selects (no change to any result)
#   -ffunction-sections -fdata-sections (with -Wl,--gc-sections at link time): every function is
#                       its own section, so what the firmware does not call is not in the image
#   -Os                 size: build with CMAKE_BUILD_TYPE=MinSizeRel (the budgets of the README's
#                       "On a microcontroller" section are -Os)
# Extra flags of your own go in the CFLAGS environment variable when CMake first configures
# (CMAKE_C_FLAGS on the command line would replace the ones set here).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
set(CMAKE_SIZE arm-none-eabi-size)
# A bare-metal compiler cannot link a test program without a startup file and linker script.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(TRICAL_ARM_CPU "cortex-m4f" CACHE STRING "Target core: cortex-m4f, cortex-m7f, cortex-m3 or cortex-m0plus")
set_property(CACHE TRICAL_ARM_CPU PROPERTY STRINGS cortex-m4f cortex-m7f cortex-m3 cortex-m0plus)
if(TRICAL_ARM_CPU STREQUAL "cortex-m4f")
  set(_trical_cpu "-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
elseif(TRICAL_ARM_CPU STREQUAL "cortex-m7f")
  set(_trical_cpu "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard")
elseif(TRICAL_ARM_CPU STREQUAL "cortex-m3")
  set(_trical_cpu "-mcpu=cortex-m3 -mfloat-abi=soft")
elseif(TRICAL_ARM_CPU STREQUAL "cortex-m0plus")
  set(_trical_cpu "-mcpu=cortex-m0plus -mfloat-abi=soft")
else()
  message(FATAL_ERROR "TRICAL_ARM_CPU must be cortex-m4f, cortex-m7f, cortex-m3 or cortex-m0plus, not '${TRICAL_ARM_CPU}'")
endif()

set(CMAKE_C_FLAGS_INIT "${_trical_cpu} -mthumb -ffunction-sections -fdata-sections -ffp-contract=off -fno-math-errno -fno-trapping-math")
set(CMAKE_ASM_FLAGS_INIT "${_trical_cpu} -mthumb")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_trical_cpu} -mthumb -Wl,--gc-sections")

# Look for libraries and headers in the toolchain's sysroot only, programs on the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
