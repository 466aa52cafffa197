# build/bench/vsearch_bench: Google Benchmark, each benchmark beside its baseline in one run.
# Not a test: the test command does not run it.
