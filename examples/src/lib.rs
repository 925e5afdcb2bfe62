//! candela-examples
