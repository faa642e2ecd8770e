# keel_solvers: populated as the layers land (see docs/design.md).
