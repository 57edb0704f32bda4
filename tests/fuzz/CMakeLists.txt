# The fuzz corpus as a regression test of every build (no libFuzzer needed), and with
# TRICAL_FUZZ=ON (clang) the libFuzzer binary fuzz_calibrate (tests/fuzz/run.sh runs it).
file(GLOB TRICAL_FUZZ_INPUTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/* ${CMAKE_CURRENT_SOURCE_DIR}/crashes/*)
add_executable(fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_replay.c ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_calibrate.c)
target_link_libraries(fuzz_replay PRIVATE trical)
add_test(NAME fuzz_corpus COMMAND fuzz_replay ${TRICAL_FUZZ_INPUTS})
if(TRICAL_FUZZ)
  add_executable(fuzz_calibrate ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_calibrate.c)
  target_compile_options(fuzz_calibrate PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(fuzz_calibrate PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_calibrate PRIVATE trical)
endif()
