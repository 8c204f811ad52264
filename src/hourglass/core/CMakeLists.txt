# The core module.
hourglass_module(core)
