//! Integration tests of the allocation module.
