# bench/: Google Benchmark of the core per-sample path on a synthetic trace,
# of the simulator (sim_bench), and (run-bench.sh) glint detect vs a scipy
# find_peaks peer on 10 M samples.
find_package(benchmark QUIET)  # Debian: libbenchmark-dev
if(NOT benchmark_FOUND)
  message(STATUS "bench: Google Benchmark not found (libbenchmark-dev), pipeline_bench not built")
  return()
endif()

add_executable(pipeline_bench pipeline_bench.cpp)
# glint_synth (the synthesiser) is defined in tools/.
target_link_libraries(pipeline_bench PRIVATE glint::core glint_synth benchmark::benchmark)

# Smoke test: one short run, so the bench always builds and runs.
add_test(NAME pipeline_bench_smoke COMMAND pipeline_bench --benchmark_min_time=0.01)
set_tests_properties(pipeline_bench_smoke PROPERTIES LABELS bench TIMEOUT 300)

# The simulator: robot-seconds per wall-second, one robot and 1,000 robots
# on 2 threads (run-bench.sh checks the targets). The smoke test runs the
# one-robot case once (the swarm's set-up takes a while).
if(TARGET glint_sim)
  add_executable(sim_bench sim_bench.cpp)
  target_link_libraries(sim_bench PRIVATE glint::sim benchmark::benchmark)
  add_test(NAME sim_bench_smoke COMMAND sim_bench --benchmark_filter=BM_OneRobot --benchmark_min_time=0.01)
  set_tests_properties(sim_bench_smoke PROPERTIES LABELS bench TIMEOUT 300)
endif()

find_program(GLINT_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(GLINT_PYTHON3)
  # The scipy peer on a short trace, scored: it must find the periods of a clean signal.
  add_test(NAME scipy_peaks_smoke
    COMMAND sh -c "set -e; d=$(mktemp -d); trap 'rm -rf $d' EXIT; \
      '$<TARGET_FILE:glint-synth>' -q -p clean -s 1 --seconds 30 -o $d/t.csv -t $d/t.json; \
      '${GLINT_PYTHON3}' '${CMAKE_CURRENT_SOURCE_DIR}/scipy_peaks.py' $d/t.csv --events $d/e.csv --summary $d/s.json; \
      '$<TARGET_FILE:glint-score>' --truth $d/t.json --events $d/e.csv --summary $d/s.json \
        --max-wrong-rate 0.001 --min-coverage 0.99 --max-dist-err 0.5")
  set_tests_properties(scipy_peaks_smoke PROPERTIES LABELS bench TIMEOUT 300)
endif()
