//! Integration tests of the mpc module.
