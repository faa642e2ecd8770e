# keel_benchmarks: populated as the layers land (see docs/design.md).
