# The fuzz corpora as regression tests of every build (no libFuzzer needed), and with
# TRICAL_FUZZ=ON (clang) the libFuzzer binaries (tests/fuzz/run.sh runs them): fuzz_calibrate
# over the calibration API (corpus/), fuzz_scan over the line scanner (corpus_scan/).
file(GLOB TRICAL_FUZZ_INPUTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/* ${CMAKE_CURRENT_SOURCE_DIR}/crashes/*)
add_executable(fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_replay.c ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_calibrate.c)
target_link_libraries(fuzz_replay PRIVATE trical)
add_test(NAME fuzz_corpus COMMAND fuzz_replay ${TRICAL_FUZZ_INPUTS})
file(GLOB TRICAL_FUZZ_SCAN_INPUTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus_scan/*
     ${CMAKE_CURRENT_SOURCE_DIR}/crashes_scan/*)
add_executable(fuzz_scan_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_replay.c ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scan.c)
target_link_libraries(fuzz_scan_replay PRIVATE trical)
add_test(NAME fuzz_scan_corpus COMMAND fuzz_scan_replay ${TRICAL_FUZZ_SCAN_INPUTS})
if(TRICAL_FUZZ)
  foreach(harness fuzz_calibrate fuzz_scan)
    add_executable(${harness} ${CMAKE_CURRENT_SOURCE_DIR}/${harness}.c)
    target_compile_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${harness} PRIVATE trical)
  endforeach()
endif()
