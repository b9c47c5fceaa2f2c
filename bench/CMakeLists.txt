# Benchmarks: each prints its figures beside its target and its baseline, measured in the same run.
find_package(benchmark REQUIRED)
