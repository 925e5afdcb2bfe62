//! candela-cpu
