// Keeps the cg module's source list non-empty until its sources land.
