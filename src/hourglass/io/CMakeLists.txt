# The io module.
hourglass_module(io DEPENDS hourglass_core)
