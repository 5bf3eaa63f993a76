// Corpus tests (in progress).
