"""Throughput benchmarks (`fluidbed bench dem`, `fluidbed bench gas`, `fluidbed bench coupled`)."""
