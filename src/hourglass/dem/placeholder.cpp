// Keeps the dem module's source list non-empty until its sources land.
