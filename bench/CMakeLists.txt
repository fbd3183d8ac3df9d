# Benchmark programs (Google Benchmark), peers timed in the same run.
