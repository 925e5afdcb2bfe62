//! Robust ray–box slab test (Ize 2013).
