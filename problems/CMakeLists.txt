# keel_problems: populated as the layers land (see docs/design.md).
