// Keeps the analysis module's source list non-empty until its sources land.
