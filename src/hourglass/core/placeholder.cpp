// Keeps the core module's source list non-empty until its sources land.
