file(GLOB TRICAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${TRICAL_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/testkit.c)
  target_link_libraries(${name} PRIVATE trical)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${TRICAL_WARNINGS})
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# Shared test vectors (tests/vectors/*.json): make_vectors writes them, vectors_match checks that
# the library still produces them (the Python tests compare the binding against the same files).
# Regenerate after an intended change: make_vectors write <source>/tests/vectors
if(TRICAL_REAL STREQUAL "double")
  add_executable(make_vectors ${CMAKE_CURRENT_SOURCE_DIR}/make_vectors.c)
  target_link_libraries(make_vectors PRIVATE trical)
  target_compile_options(make_vectors PRIVATE ${TRICAL_WARNINGS})
  add_test(NAME vectors_match COMMAND make_vectors check ${CMAKE_SOURCE_DIR}/tests/vectors)
endif()
