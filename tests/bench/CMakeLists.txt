add_executable(glint_bench bench_render.cpp)
target_compile_features(glint_bench PRIVATE cxx_std_20)
target_link_libraries(glint_bench PRIVATE glint::renderer glint::benchmark glint::warnings)
