// Removed once nn/ has sources.
