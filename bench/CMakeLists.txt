# SPDX-License-Identifier: Apache-2.0
# Benchmarks (not tests): build/release/bench/hehpa_step_benchmark, and `hehpa-emu bench` for percentiles.
add_executable(hehpa_step_benchmark step_benchmark.cpp)
target_link_libraries(hehpa_step_benchmark PRIVATE hehpa::hil benchmark::benchmark_main)
