//! candela-tests
