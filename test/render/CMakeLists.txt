handeye_check_test(NAME test_render SOURCES test_render.c LIBS hrender TIMEOUT 60)
# The blur's allocations are counted through a malloc wrapper (see test_render.c).
target_link_options(test_render PRIVATE -Wl,--wrap=malloc)

# The renderer's figures (run by 'make bench' / tools/handeye bench).
add_executable(bench_render bench_render.c)
target_compile_options(bench_render PRIVATE ${HANDEYE_WARN})
target_link_libraries(bench_render PRIVATE hrender bench_baseline m)
set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
