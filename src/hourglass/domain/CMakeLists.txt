# The domain module: the MPI domain decomposition (built with HOURGLASS_MPI).
hourglass_module(domain DEPENDS hourglass_dem hourglass_io hourglass_core)
target_link_libraries(hourglass_domain PUBLIC MPI::MPI_CXX)
target_compile_definitions(hourglass_domain PUBLIC HOURGLASS_HAVE_MPI=1)
