# keel_cli: populated as the layers land (see docs/design.md).
